# rwbc-service --robot config/robots/baxter. The URDF stays where it is: RWBC_SHARED_DIR names
# the folder that holds models/ (the tests' third-party URDFs).
urdf: ${RWBC_SHARED_DIR}/models/erd_baxter.urdf
model: model.yaml
collision: collision.yaml
controller: controller.yaml

goals:
  max_distance_m: 2.0      # from the URDF's root link (the default reach_frame)
