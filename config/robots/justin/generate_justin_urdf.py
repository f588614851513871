#!/usr/bin/env python3
"""Generates justin.urdf, the Justin-like wheeled humanoid of control law §14.

Usage: python3 generate_justin_urdf.py [output.urdf]   (default: justin.urdf next to this file)

Standard library only (numpy is not on the project's machines); the small 3x3 linear algebra
below is enough. The generator checks what it writes: every rpy is recomposed and compared
with the rotation it encodes, every inertia is positive definite and satisfies the triangle
inequality, and the zero-pose figures (shoulders, TCPs, total mass) are printed.

Conventions and choices (others rely on them):
- base_link (the platform) has its origin on the floor under the platform centre. The base
  plate is at z = PLATE_Z = 0.1 m; the torso base sits at z = 0.5884 m above the floor.
- Modified DH (Craig) rows [d, theta_offset, a, alpha]: joint i's origin in link i-1 is
  TransX(a) RotX(alpha) RotZ(theta_offset) TransZ(d); the joint axis is z.
- The left arm base is the right arm base mirrored in the sagittal plane of torso_link_4
  (its z axis, which is world y at q = 0): p_L = S p_R, R_L = S R_R S RotX(pi) with
  S = diag(1, 1, -1), i.e. R_L = [[-0.866, 0, 0.5], [0, -1, 0], [0.5, 0, 0.866]]. Checked below: with
  the left arm's own DH rows of §14 every zero-pose left arm frame and joint axis is the mirror
  image of the right arm's.
- Wheel modules: leg joint at the nominal wheel xy on the plate (z = PLATE_Z), prismatic along the
  horizontal radial direction; steer axis vertical through the wheel contact point (no caster
  trail); wheel centre 0.08 m above the floor, wheel axis = steer link y. At q = 0 the contact
  points are the nominal positions.
"""

import math
import sys
from pathlib import Path

# ----------------------------------------------------------------------------- 3x3 algebra


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def matvec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def add(u, v):
    return [u[i] + v[i] for i in range(3)]


def sub(u, v):
    return [u[i] - v[i] for i in range(3)]


def scale(s, v):
    return [s * x for x in v]


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def cross(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def det(a):
    return (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))


def eye():
    return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def rot_x(t):
    c, s = math.cos(t), math.sin(t)
    return [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]


def rot_y(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]


def rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


def max_abs_diff(a, b):
    return max(abs(a[i][j] - b[i][j]) for i in range(3) for j in range(3))


def orthonormalise(r):
    """Nearest rotation (Gram-Schmidt on the columns; the inputs are already close)."""
    x = [r[i][0] for i in range(3)]
    y = [r[i][1] for i in range(3)]
    x = scale(1.0 / norm(x), x)
    y = sub(y, scale(sum(x[i] * y[i] for i in range(3)), x))
    y = scale(1.0 / norm(y), y)
    z = cross(x, y)
    return [[x[i], y[i], z[i]] for i in range(3)]


def rpy_from_matrix(r):
    """URDF rpy with R = Rz(yaw) Ry(pitch) Rx(roll); robust at pitch = ±pi/2."""
    sp = -r[2][0]
    if abs(sp) > 1.0 - 1e-12:
        pitch = math.copysign(math.pi / 2, sp)
        roll = 0.0
        yaw = math.atan2(-r[0][1], r[1][1])
    else:
        pitch = math.asin(sp)
        roll = math.atan2(r[2][1], r[2][2])
        yaw = math.atan2(r[1][0], r[0][0])
    rpy = [roll, pitch, yaw]
    back = matmul(rot_z(yaw), matmul(rot_y(pitch), rot_x(roll)))
    assert max_abs_diff(back, r) < 1e-9, f"rpy round trip failed for {r}"
    return rpy


def sym_eigenvalues(m):
    """Eigenvalues of a symmetric 3x3 matrix (closed form), ascending."""
    p1 = m[0][1] ** 2 + m[0][2] ** 2 + m[1][2] ** 2
    q = (m[0][0] + m[1][1] + m[2][2]) / 3.0
    if p1 < 1e-30:
        return sorted([m[0][0], m[1][1], m[2][2]])
    p2 = sum((m[i][i] - q) ** 2 for i in range(3)) + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    b = [[(m[i][j] - (q if i == j else 0.0)) / p for j in range(3)] for i in range(3)]
    r = max(-1.0, min(1.0, det(b) / 2.0))
    phi = math.acos(r) / 3.0
    e1 = q + 2.0 * p * math.cos(phi)
    e3 = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    e2 = 3.0 * q - e1 - e3
    return sorted([e1, e2, e3])


class Pose:
    """Rigid transform (rotation matrix, translation)."""

    def __init__(self, r=None, p=None):
        self.r = r if r is not None else eye()
        self.p = p if p is not None else [0.0, 0.0, 0.0]

    def __mul__(self, other):
        return Pose(matmul(self.r, other.r), add(matvec(self.r, other.p), self.p))

    def inverse(self):
        rt = transpose(self.r)
        return Pose(rt, scale(-1.0, matvec(rt, self.p)))

    def apply(self, v):
        return add(matvec(self.r, v), self.p)


def mdh(d, theta, a, alpha):
    """Craig's modified DH: TransX(a) RotX(alpha) RotZ(theta) TransZ(d)."""
    return Pose(rot_x(alpha), [a, 0.0, 0.0]) * Pose(rot_z(theta), [0.0, 0.0, d])


# ----------------------------------------------------------------------------- robot data

PI = math.pi
DEG = PI / 180.0
PLATE_Z = 0.1
# §14 gives the torso base 0.5884 m up; measured from the floor the shoulders come out at
# z = 1.484 m, nearest the stated ≈ 1.47 m (from the plate they would be at 1.584 m).
TORSO_BASE_Z = 0.5884
WHEEL_RADIUS = 0.08
WHEEL_WIDTH = 0.05
VIRTUAL_MASS = 0.001
WHEELS = {"fl": (0.343, 0.257), "fr": (0.343, -0.257), "rl": (-0.343, 0.257), "rr": (-0.343, -0.257)}

TORSO_DH = [[0.1055, 0.0, 0.0, 0.0], [0.0, -PI / 2, 0.0, -PI / 2], [0.0, 0.0, 0.3, 0.0],
            [0.0, 0.0, 0.3, 0.0]]
TORSO_LIMITS = [(-120 * DEG, 120 * DEG), (-90 * DEG, 90 * DEG), (0.0, 135 * DEG), (-135 * DEG, 0.0)]
TORSO_MASSES = [4.65, 5.47, 2.93, 5.76]

RIGHT_ARM_DH = [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, PI / 2], [0.4, -PI / 2, 0.0, -PI / 2],
                [0.0, 0.0, 0.0, PI / 2], [0.39, -PI, 0.0, -PI / 2], [0.0, PI / 2, 0.0, PI / 2],
                [0.0, -PI / 2, 0.0, PI / 2]]
LEFT_ARM_DH = [[0.0, 0.0, 0.0, PI], [0.0, 0.0, 0.0, PI / 2], [-0.4, -PI / 2, 0.0, -PI / 2],
               [0.0, 0.0, 0.0, PI / 2], [-0.39, 0.0, 0.0, -PI / 2], [0.0, PI / 2, 0.0, -PI / 2],
               [0.0, -PI / 2, 0.0, -PI / 2]]
ARM_LIMITS = [(-170 * DEG, 170 * DEG), (-120 * DEG, 120 * DEG), (-170 * DEG, 170 * DEG),
              (-120 * DEG, 120 * DEG), (-170 * DEG, 170 * DEG), (-45 * DEG, 80 * DEG),
              (-45 * DEG, 135 * DEG)]
ARM_EFFORTS = [176.0, 176.0, 100.0, 100.0, 100.0, 30.0, 30.0]
ARM_VELOCITY = 1.9
ARM_MASSES = [2.64, 2.33, 2.24, 2.20, 1.10, 1.64, 0.68]
ARM_RADIUS = 0.065
TCP_OFFSET = 0.118

R_RIGHT_ARM_BASE = orthonormalise([[-0.866, 0.0, 0.5], [0.0, 1.0, 0.0], [-0.5, 0.0, -0.866]])
P_RIGHT_ARM_BASE = [0.190, 0.088, -0.256]
MIRROR = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]  # sagittal plane of torso_link_4
# S R S alone would send the left arm inward with §14's left DH rows (their d's are negated and the
# first row starts with RotX(pi)); a half turn about the base x axis makes it the mirror image.
R_LEFT_ARM_BASE = matmul(MIRROR, matmul(R_RIGHT_ARM_BASE, matmul(MIRROR, rot_x(PI))))
P_LEFT_ARM_BASE = matvec(MIRROR, P_RIGHT_ARM_BASE)

HEAD_DH = [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, -PI / 2]]
R_HEAD_BASE = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
P_HEAD_BASE = [0.235, 0.088, 0.0]

PALM_MASS = 0.8
HAND_MASS = 2.0
FINGER_LINK_MASS = (HAND_MASS - PALM_MASS) / 12.0
PHALANX_LENGTH = 0.04
HEAD_MASS = 3.0
NECK_LINK_MASS = 0.5

# ----------------------------------------------------------------------------- inertia shapes


def box_inertia(m, sx, sy, sz):
    return [m * (sy * sy + sz * sz) / 12.0, m * (sx * sx + sz * sz) / 12.0,
            m * (sx * sx + sy * sy) / 12.0]


def cylinder_inertia(m, radius, length):
    """Principal moments of a solid cylinder along its local z."""
    i_xx = m * (3.0 * radius * radius + length * length) / 12.0
    return [i_xx, i_xx, m * radius * radius / 2.0]


def frame_with_z(axis):
    """A rotation whose z column is the unit vector axis."""
    z = scale(1.0 / norm(axis), axis)
    helper = [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0]
    x = cross(helper, z)
    x = scale(1.0 / norm(x), x)
    y = cross(z, x)
    return [[x[i], y[i], z[i]] for i in range(3)]


def rotated_inertia(r, principal):
    d = [[principal[0], 0.0, 0.0], [0.0, principal[1], 0.0], [0.0, 0.0, principal[2]]]
    return matmul(r, matmul(d, transpose(r)))


def segment_inertial(mass, a, b, radius):
    """Solid cylinder from point a to point b (link coordinates)."""
    axis = sub(b, a)
    length = norm(axis)
    return (mass, scale(0.5, add(a, b)),
            rotated_inertia(frame_with_z(axis), cylinder_inertia(mass, radius, length)))


def box_inertial(mass, centre, size):
    return (mass, list(centre), rotated_inertia(eye(), box_inertia(mass, *size)))


def check_inertia(link, inertial):
    mass, _, tensor = inertial
    assert mass > 0.0, f"{link}: mass must be positive"
    for i in range(3):
        for j in range(3):
            assert abs(tensor[i][j] - tensor[j][i]) < 1e-15, f"{link}: inertia not symmetric"
    ev = sym_eigenvalues(tensor)
    assert ev[0] > 0.0, f"{link}: inertia not positive definite: {ev}"
    tol = 1e-12 * max(ev)
    assert ev[0] + ev[1] >= ev[2] - tol, f"{link}: triangle inequality violated: {ev}"


# ----------------------------------------------------------------------------- tree builder


class Robot:
    def __init__(self, name):
        self.name = name
        self.links = []  # (name, inertial or None, collisions)
        self.joints = []  # dict
        self.X_W = {}  # zero-pose world transform of each link
        self.masses = {}

    def add_link(self, name, inertial=None, collisions=()):
        if inertial is not None:
            check_inertia(name, inertial)
            self.masses[name] = inertial[0]
        self.links.append((name, inertial, list(collisions)))

    def add_joint(self, name, jtype, parent, child, origin, axis=(0.0, 0.0, 1.0), limit=None):
        self.joints.append(dict(name=name, type=jtype, parent=parent, child=child, origin=origin,
                                axis=list(axis), limit=limit))
        self.X_W[child] = self.X_W[parent] * origin

    def movable_joints(self):
        return [j for j in self.joints if j["type"] != "fixed"]

    def to_xml(self):
        out = ['<?xml version="1.0"?>',
               "<!-- Generated by generate_justin_urdf.py from control law §14. Do not edit; "
               "regenerate. -->",
               f'<robot name="{self.name}">']
        for name, inertial, collisions in self.links:
            out.append(f'  <link name="{name}">')
            if inertial is not None:
                mass, com, t = inertial
                out.append("    <inertial>")
                out.append(f'      <origin xyz="{fmt_vec(com)}" rpy="0 0 0"/>')
                out.append(f'      <mass value="{fmt(mass)}"/>')
                out.append(f'      <inertia ixx="{fmt(t[0][0])}" ixy="{fmt(t[0][1])}" '
                           f'ixz="{fmt(t[0][2])}" iyy="{fmt(t[1][1])}" iyz="{fmt(t[1][2])}" '
                           f'izz="{fmt(t[2][2])}"/>')
                out.append("    </inertial>")
            for origin, geometry in collisions:
                out.append("    <collision>")
                out.append(f'      <origin xyz="{fmt_vec(origin.p)}" '
                           f'rpy="{fmt_vec(rpy_from_matrix(origin.r))}"/>')
                out.append(f"      <geometry>{geometry}</geometry>")
                out.append("    </collision>")
            out.append("  </link>")
        for j in self.joints:
            o = j["origin"]
            out.append(f'  <joint name="{j["name"]}" type="{j["type"]}">')
            out.append(f'    <parent link="{j["parent"]}"/>')
            out.append(f'    <child link="{j["child"]}"/>')
            out.append(f'    <origin xyz="{fmt_vec(o.p)}" rpy="{fmt_vec(rpy_from_matrix(o.r))}"/>')
            if j["type"] != "fixed":
                out.append(f'    <axis xyz="{fmt_vec(j["axis"])}"/>')
            if j["limit"] is not None:
                lo, hi, effort, velocity = j["limit"]
                if j["type"] == "continuous":
                    out.append(f'    <limit effort="{fmt(effort)}" velocity="{fmt(velocity)}"/>')
                else:
                    out.append(f'    <limit lower="{fmt(lo)}" upper="{fmt(hi)}" '
                               f'effort="{fmt(effort)}" velocity="{fmt(velocity)}"/>')
            out.append("  </joint>")
        out.append("</robot>")
        return "\n".join(out) + "\n"


def fmt(x):
    if abs(x) < 1e-15:
        x = 0.0
    s = f"{x:.10g}"
    return "0" if s == "-0" else s


def fmt_vec(v):
    return " ".join(fmt(x) for x in v)


def virtual_inertial():
    return (VIRTUAL_MASS, [0.0, 0.0, 0.0], [[1e-6, 0, 0], [0, 1e-6, 0], [0, 0, 1e-6]])


def dh_chain_inertial(mass, next_point, parent_point, radius):
    """Inertia of a DH link: a cylinder to the next joint, else half-way back to the parent
    joint, else (both joints coincide with the origin) a compact box around the origin."""
    origin = [0.0, 0.0, 0.0]
    if norm(next_point) > 0.02:
        return segment_inertial(mass, origin, next_point, radius)
    if norm(parent_point) > 0.02:
        return segment_inertial(mass, origin, scale(0.5, parent_point), radius)
    side = 2.0 * radius
    return box_inertial(mass, origin, (side, side, side))


def build():
    robot = Robot("justin")
    robot.X_W["world"] = Pose()
    robot.add_link("world")

    # Virtual planar base.
    big = 100.0
    robot.add_link("base_x_link", virtual_inertial())
    robot.add_joint("base_x_joint", "prismatic", "world", "base_x_link", Pose(), (1, 0, 0),
                    (-big, big, 1e4, 2.0))
    robot.add_link("base_y_link", virtual_inertial())
    robot.add_joint("base_y_joint", "prismatic", "base_x_link", "base_y_link", Pose(), (0, 1, 0),
                    (-big, big, 1e4, 2.0))
    plate_size = (0.70, 0.52, 0.16)
    base_inertial = box_inertial(150.0, (0.0, 0.0, PLATE_Z), plate_size)
    robot.add_link("base_link", base_inertial,
                   [(Pose(p=[0.0, 0.0, PLATE_Z]), f'<box size="{fmt_vec(plate_size)}"/>')])
    robot.add_joint("base_theta_joint", "continuous", "base_y_link", "base_link", Pose(),
                    (0, 0, 1), (0, 0, 1e4, 2.0))

    # Wheel modules.
    wheel_axis_rot = rot_x(PI / 2)  # cylinder axis (z) onto the steer link's y axis
    for s, (x, y) in WHEELS.items():
        radial = [x / math.hypot(x, y), y / math.hypot(x, y), 0.0]
        robot.add_link(f"leg_{s}_link", box_inertial(2.0, (0.0, 0.0, 0.0), (0.08, 0.08, 0.04)))
        robot.add_joint(f"leg_{s}_joint", "prismatic", "base_link", f"leg_{s}_link",
                        Pose(p=[x, y, PLATE_Z]), radial, (-0.05, 0.10, 500.0, 0.2))
        robot.add_link(f"steer_{s}_link",
                       segment_inertial(1.5, [0.0, 0.0, -0.02], [0.0, 0.0, 0.0], 0.04))
        robot.add_joint(f"steer_{s}_joint", "continuous", f"leg_{s}_link", f"steer_{s}_link",
                        Pose(), (0, 0, 1), (0, 0, 50.0, 5.0))
        wheel = (1.0, [0.0, 0.0, 0.0],
                 rotated_inertia(wheel_axis_rot, cylinder_inertia(1.0, WHEEL_RADIUS, WHEEL_WIDTH)))
        robot.add_link(f"wheel_{s}_link", wheel,
                       [(Pose(wheel_axis_rot), f'<cylinder radius="{fmt(WHEEL_RADIUS)}" '
                                              f'length="{fmt(WHEEL_WIDTH)}"/>')])
        robot.add_joint(f"wheel_{s}_joint", "continuous", f"steer_{s}_link", f"wheel_{s}_link",
                        Pose(p=[0.0, 0.0, WHEEL_RADIUS - PLATE_Z]), (0, 1, 0), (0, 0, 50.0, 25.0))

    # Torso.
    robot.add_link("torso_base_link")
    robot.add_joint("torso_base_joint", "fixed", "base_link", "torso_base_link",
                    Pose(p=[0.0, 0.0, TORSO_BASE_Z]))
    parent = "torso_base_link"
    origins = [mdh(*row) for row in TORSO_DH]
    for i in range(4):
        name = f"torso_link_{i + 1}"
        if i == 0:
            inertial = segment_inertial(TORSO_MASSES[0], [0, 0, -0.1055], [0, 0, 0.05], 0.11)
        elif i < 3:
            inertial = segment_inertial(TORSO_MASSES[i], [0, 0, 0], origins[i + 1].p, 0.09)
        else:  # the chest: spans both shoulders and carries the neck
            inertial = box_inertial(TORSO_MASSES[3], (0.12, 0.04, 0.0), (0.24, 0.22, 0.40))
        robot.add_link(name, inertial)
        robot.add_joint(f"torso_joint_{i + 1}", "revolute", parent, name, origins[i], (0, 0, 1),
                        (TORSO_LIMITS[i][0], TORSO_LIMITS[i][1], 300.0, 1.5))
        parent = name
    robot.add_link("torso_frame")
    robot.add_joint("torso_frame_joint", "fixed", "torso_link_4", "torso_frame", Pose())

    # Arms and hands.
    for side, dh, r_base, p_base in (("right", RIGHT_ARM_DH, R_RIGHT_ARM_BASE, P_RIGHT_ARM_BASE),
                                     ("left", LEFT_ARM_DH, R_LEFT_ARM_BASE, P_LEFT_ARM_BASE)):
        robot.add_link(f"{side}_arm_base_link")
        robot.add_joint(f"{side}_arm_base_joint", "fixed", "torso_link_4", f"{side}_arm_base_link",
                        Pose(r_base, p_base))
        origins = [mdh(*row) for row in dh] + [Pose(p=[0.0, 0.0, TCP_OFFSET])]
        parent = f"{side}_arm_base_link"
        for i in range(7):
            name = f"{side}_arm_link_{i + 1}"
            next_point = origins[i + 1].p
            parent_point = origins[i].inverse().p
            radius = ARM_RADIUS if i < 5 else 0.05
            robot.add_link(name, dh_chain_inertial(ARM_MASSES[i], next_point, parent_point,
                                                   radius))
            lo, hi = ARM_LIMITS[i]
            robot.add_joint(f"{side}_arm_joint_{i + 1}", "revolute", parent, name, origins[i],
                            (0, 0, 1), (lo, hi, ARM_EFFORTS[i], ARM_VELOCITY))
            parent = name
        robot.add_link(f"{side}_tcp")
        robot.add_joint(f"{side}_tcp_joint", "fixed", f"{side}_arm_link_7", f"{side}_tcp",
                        origins[7])
        add_hand(robot, side)

    # Neck and head.
    robot.add_link("head_base_link")
    robot.add_joint("head_base_joint", "fixed", "torso_link_4", "head_base_link",
                    Pose(R_HEAD_BASE, P_HEAD_BASE))
    robot.add_link("neck_link_1", segment_inertial(NECK_LINK_MASS, [0, 0, -0.05], [0, 0, 0], 0.04))
    robot.add_joint("neck_joint_1", "revolute", "head_base_link", "neck_link_1", mdh(*HEAD_DH[0]),
                    (0, 0, 1), (-45 * DEG, 45 * DEG, 20.0, 2.0))
    # The head_link frame: x forward, y down, z left at q = 0; the head box sits 0.1 m above the
    # tilt axis and 0.03 m in front of it.
    robot.add_link("head_link", box_inertial(HEAD_MASS - NECK_LINK_MASS, (0.03, -0.10, 0.0),
                                             (0.20, 0.22, 0.18)))
    robot.add_joint("neck_joint_2", "revolute", "neck_link_1", "head_link", mdh(*HEAD_DH[1]),
                    (0, 0, 1), (-22.5 * DEG, 45 * DEG, 20.0, 2.0))
    return robot


def add_hand(robot, side):
    """Palm on the flange plus four 3-joint fingers pointing along the flange z axis."""
    palm = f"{side}_hand_link"
    robot.add_link(palm, box_inertial(PALM_MASS, (0.0, 0.0, 0.04), (0.10, 0.09, 0.06)))
    robot.add_joint(f"{side}_hand_joint", "fixed", f"{side}_arm_link_7", palm, Pose())
    # Finger bases on the palm top (z = 0.07); finger 4 (thumb) on the palm side, pointing inward.
    bases = {1: Pose(p=[0.03, 0.0, 0.07]), 2: Pose(p=[0.0, 0.0, 0.07]),
             3: Pose(p=[-0.03, 0.0, 0.07]), 4: Pose(rot_x(-PI / 3), [0.0, 0.045, 0.03])}
    for f, base in bases.items():
        parent = palm
        for j in range(1, 4):
            link = f"{side}_hand_finger_{f}_link_{j}"
            robot.add_link(link, segment_inertial(FINGER_LINK_MASS, [0, 0, 0],
                                                  [0, 0, PHALANX_LENGTH], 0.01))
            origin = base if j == 1 else Pose(p=[0.0, 0.0, PHALANX_LENGTH])
            if j == 1:  # abduction
                axis, lo, hi = (1, 0, 0), -20 * DEG, 20 * DEG
            else:  # flexion
                axis, lo, hi = (0, 1, 0), 0.0, 90 * DEG
            robot.add_joint(f"{side}_hand_finger_{f}_joint_{j}", "revolute", parent, link, origin,
                            axis, (lo, hi, 5.0, 3.0))
            parent = link


# ----------------------------------------------------------------------------- checks


def check(robot):
    movable = robot.movable_joints()
    assert len(movable) == 59, f"expected 59 movable joints, got {len(movable)}"
    names = [n for n, _, _ in robot.links]
    assert len(names) == len(set(names)), "duplicate link names"
    children = [j["child"] for j in robot.joints]
    assert len(children) == len(set(children)), "a link is the child of two joints"
    X = robot.X_W
    for s, (x, y) in WHEELS.items():
        contact = X[f"wheel_{s}_link"].apply([0.0, 0.0, -WHEEL_RADIUS])
        assert max(abs(contact[0] - x), abs(contact[1] - y), abs(contact[2])) < 1e-12, s
    # The left arm must be the mirror image of the right arm in the world xz plane.
    for name in [f"arm_link_{i}" for i in range(1, 8)] + ["tcp"]:
        pr, pl = X[f"right_{name}"].p, X[f"left_{name}"].p
        assert max(abs(pr[0] - pl[0]), abs(pr[1] + pl[1]), abs(pr[2] - pl[2])) < 1e-9, (
            f"left {name} at {pl} is not the mirror of right {name} at {pr}")
        zr = X[f"right_{name}"].r
        zl = X[f"left_{name}"].r
        # Joint axes (z columns) mirror as axial vectors up to sign.
        ar = [zr[i][2] for i in range(3)]
        al = [zl[i][2] for i in range(3)]
        mirrored = [ar[0], -ar[1], ar[2]]
        dot = sum(mirrored[i] * al[i] for i in range(3))
        assert abs(abs(dot) - 1.0) < 1e-9, f"{name}: left axis {al} vs mirrored right {mirrored}"


def report(robot):
    X = robot.X_W
    total = sum(robot.masses.values())
    lines = [f"movable joints: {len(robot.movable_joints())}", f"total mass: {total:.3f} kg"]
    for name in ("torso_link_4", "right_arm_base_link", "left_arm_base_link", "right_arm_link_4",
                 "left_arm_link_4", "right_tcp", "left_tcp", "head_link"):
        lines.append(f"{name:22s} at q=0: " + fmt_vec([round(v, 4) for v in X[name].p]))
    return "\n".join(lines)


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("justin.urdf")
    robot = build()
    check(robot)
    out.write_text(robot.to_xml())
    print(f"wrote {out}")
    print(report(robot))


if __name__ == "__main__":
    main()
