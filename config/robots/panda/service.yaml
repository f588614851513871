# rwbc-service --robot config/robots/panda. The URDF stays where it is: RWBC_SHARED_DIR names
# the folder that holds models/ (the tests' third-party URDFs).
urdf: ${RWBC_SHARED_DIR}/models/erd_panda_collision.urdf
model: model.yaml
collision: collision.yaml
controller: controller.yaml

goals:
  max_distance_m: 1.2      # from the URDF's root link (the default reach_frame)
