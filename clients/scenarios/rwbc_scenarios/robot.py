"""The robot package a scenario runs (run_scenario.py --robot DIR): its files as the processes
find them (service.yaml names the URDF, model.yaml, collision.yaml and controller.yaml; plant.yaml
beside it), what model.yaml says (TCP and torso frames, the wheel modules), the URDF's joints and
DIR/scenarios.yaml, the robot data of the scenarios (start poses, the links pushed and watched).
Every joint and link name a scenario uses comes from these files, none from the code; a key a
scenario needs and the package lacks stops it with the file and the key (ScenarioError)."""

import math
import os
import re
import xml.etree.ElementTree as ElementTree

from .processes import ScenarioError


def load_yaml(path):
    """The document of a YAML file ({} if empty); ScenarioError if it is missing or malformed."""
    try:
        import yaml
    except ImportError:
        raise ScenarioError("PyYAML is missing: the runner reads the robot package's YAML files "
                            "(apt-get install python3-yaml, or run it with /usr/bin/python3)")
    try:
        with open(path) as f:
            return yaml.safe_load(f) or {}
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read it ({e.strerror})")
    except yaml.YAMLError as e:
        raise ScenarioError(f"{path}: YAML syntax error: {e}")


class RobotPackage:
    """One robot package folder, read as rwbc::config::FindRobotPackage reads it."""

    FILES = ("urdf", "model", "collision", "controller")  # service.yaml's paths

    def __init__(self, folder):
        self.folder = os.path.abspath(folder)
        if not os.path.isdir(self.folder):
            raise ScenarioError(f"{folder}: not a folder (expected a robot package: service.yaml, "
                                "plant.yaml, the URDF, model.yaml, collision.yaml, "
                                "controller.yaml)")
        self.service_yaml = os.path.join(self.folder, "service.yaml")
        self.plant_yaml = os.path.join(self.folder, "plant.yaml")
        for path in (self.service_yaml, self.plant_yaml):
            if not os.path.isfile(path):
                raise ScenarioError(f"{path}: missing (a robot package has service.yaml and "
                                    "plant.yaml)")
        service = load_yaml(self.service_yaml)
        self.files = {key: self.file_path(service, key) for key in self.FILES}
        self.model_yaml = self.files["model"]
        self.model = load_yaml(self.model_yaml)
        self.scenarios_yaml = os.path.join(self.folder, "scenarios.yaml")
        self._scenarios = None
        self._child_links = None

    def file_path(self, service, key):
        """service.yaml's path `key`: ${NAME} expanded, relative to the package folder."""
        text = service.get(key) if isinstance(service, dict) else None
        if not isinstance(text, str) or not text:
            raise ScenarioError(f"{self.service_yaml}: key {key} missing (expected a file path)")

        def variable(m):
            value = os.environ.get(m.group(1))
            if not value:
                raise ScenarioError(f"{self.service_yaml}: {key}: the environment variable "
                                    f"{m.group(1)} is not set (it names a folder of this path)")
            return value
        path = os.path.normpath(os.path.join(self.folder, re.sub(r"\$\{([^}]*)\}", variable, text)))
        if not os.path.isfile(path):
            raise ScenarioError(f"{self.service_yaml}: {key}: no such file: {path}")
        return path

    # ---- model.yaml ----------------------------------------------------------------------

    def model_key(self, key, why):
        if key not in self.model:
            raise ScenarioError(f"{self.model_yaml}: no key {key} ({why})")
        return self.model[key]

    def tcp_frame(self, tcp, why):
        """The frame (URDF link) of TCP `tcp` (model.yaml tcp_frames)."""
        frames = self.model_key("tcp_frames", why)
        if not isinstance(frames, dict) or tcp not in frames:
            raise ScenarioError(f"{self.model_yaml}: no key tcp_frames.{tcp} ({why})")
        return frames[tcp]

    def torso_link(self, why):
        """The torso frame (URDF link) of the torso goals (model.yaml's key of that name)."""
        return self.model_key("torso_frame", why)

    def tcp_frames(self):
        """model.yaml's TCP frames in its order ([] for none)."""
        frames = self.model.get("tcp_frames") or {}
        return list(frames.values()) if isinstance(frames, dict) else []

    def wheels(self, why):
        """model.yaml's base_wheels, in its order (the controller's wheel order), each with
        name, xy (nominal_xy), leg_link and steer_link (the URDF child links of its leg and
        steering joints)."""
        out = []
        for i, w in enumerate(self.model_key("base_wheels", why) or []):
            where = f"base_wheels[{i}]"
            for key in ("name", "nominal_xy", "leg_joint", "steer_joint"):
                if not isinstance(w, dict) or key not in w:
                    raise ScenarioError(f"{self.model_yaml}: no key {where}.{key} ({why})")
            out.append({"name": str(w["name"]), "xy": tuple(float(v) for v in w["nominal_xy"]),
                        "leg_link": self.child_link(w["leg_joint"], f"{where}.leg_joint"),
                        "steer_link": self.child_link(w["steer_joint"],
                                                      f"{where}.steer_joint")})
        if not out:
            raise ScenarioError(f"{self.model_yaml}: base_wheels is empty ({why})")
        return out

    def wheel_links(self):
        """The URDF links of the wheels (model.yaml base_wheels wheel_joint): their contacts
        with the floor are not robot contacts. [] for a robot without wheel modules."""
        return [self.child_link(w["wheel_joint"], f"base_wheels[{i}].wheel_joint")
                for i, w in enumerate(self.model.get("base_wheels") or [])
                if isinstance(w, dict) and "wheel_joint" in w]

    # ---- the URDF ------------------------------------------------------------------------

    def child_link(self, joint, named_by):
        """The child link of URDF joint `joint` (named by model.yaml's key `named_by`)."""
        if self._child_links is None:
            try:
                root = ElementTree.parse(self.files["urdf"]).getroot()
            except (OSError, ElementTree.ParseError) as e:
                raise ScenarioError(f"{self.files['urdf']}: cannot read the URDF: {e}")
            self._child_links = {j.get("name"): j.find("child").get("link")
                                 for j in root.iter("joint") if j.find("child") is not None}
        if joint not in self._child_links:
            raise ScenarioError(f"{self.files['urdf']}: no joint {joint} ({self.model_yaml} "
                                f"{named_by})")
        return self._child_links[joint]

    # ---- scenarios.yaml ------------------------------------------------------------------

    def scenario_key(self, scenario, key):
        """scenarios.yaml's `scenario`.`key`: the robot data the scenario needs."""
        if self._scenarios is None:
            if not os.path.isfile(self.scenarios_yaml):
                raise ScenarioError(f"{self.scenarios_yaml}: missing (scenario {scenario} needs "
                                    f"its key {scenario}.{key}: the robot data of the scenarios)")
            self._scenarios = load_yaml(self.scenarios_yaml)
        section = self._scenarios.get(scenario) if isinstance(self._scenarios, dict) else None
        if not isinstance(section, dict) or key not in section:
            raise ScenarioError(f"{self.scenarios_yaml}: no key {scenario}.{key} (scenario "
                                f"{scenario} needs it)")
        return section[key]

    def scenario_pose(self, scenario, key):
        """scenarios.yaml's `scenario`.`key` as {joint: position}."""
        pose = self.scenario_key(scenario, key)
        if not isinstance(pose, dict) or not pose or not all(
                isinstance(v, (int, float)) and math.isfinite(v) for v in pose.values()):
            raise ScenarioError(f"{self.scenarios_yaml}: {scenario}.{key}: expected a map "
                                "{joint: position}")
        return pose

    def scenario_names(self, scenario, key, count=None):
        """scenarios.yaml's `scenario`.`key` as a list of names (of `count` if given)."""
        names = self.scenario_key(scenario, key)
        names = [names] if isinstance(names, str) else names
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names) or \
                (count is not None and len(names) != count):
            raise ScenarioError(f"{self.scenarios_yaml}: {scenario}.{key}: expected "
                                + (f"{count} names" if count else "a list of names"))
        return names

    def scenario_vector(self, scenario, key, size):
        v = self.scenario_key(scenario, key)
        if not isinstance(v, list) or len(v) != size or not all(
                isinstance(x, (int, float)) for x in v):
            raise ScenarioError(f"{self.scenarios_yaml}: {scenario}.{key}: expected {size} "
                                "numbers")
        return [float(x) for x in v]
