#include "model_init_urdf.hpp"

#include <tinyxml2.h>

#include <sstream>
#include <stdexcept>

namespace rwbc::tools {
namespace {

Eigen::Vector3d ReadTriple(const tinyxml2::XMLElement* e, const char* attribute) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  const char* text = e != nullptr ? e->Attribute(attribute) : nullptr;
  if (text == nullptr) return v;
  std::istringstream in(text);
  in >> v.x() >> v.y() >> v.z();
  return v;
}

/// URDF origin: translation xyz and rotation R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Isometry3d ReadOrigin(const tinyxml2::XMLElement* parent) {
  const tinyxml2::XMLElement* o = parent->FirstChildElement("origin");
  const Eigen::Vector3d rpy = ReadTriple(o, "rpy");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = ReadTriple(o, "xyz");
  X.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return X;
}

double ReadDouble(const tinyxml2::XMLElement* e, const char* attribute) {
  return e != nullptr ? e->DoubleAttribute(attribute, 0.0) : 0.0;
}

UrdfCollision ReadCollision(const tinyxml2::XMLElement* c) {
  UrdfCollision out;
  out.X_LC = ReadOrigin(c);
  const tinyxml2::XMLElement* g = c->FirstChildElement("geometry");
  const tinyxml2::XMLElement* shape = g != nullptr ? g->FirstChildElement() : nullptr;
  if (shape == nullptr) return out;
  const std::string kind = shape->Name();
  out.radius = ReadDouble(shape, "radius");
  out.length = ReadDouble(shape, "length");
  if (kind == "sphere") out.kind = UrdfCollision::Kind::kSphere;
  if (kind == "cylinder") out.kind = UrdfCollision::Kind::kCylinder;
  if (kind == "capsule") out.kind = UrdfCollision::Kind::kCapsule;
  if (kind == "mesh") out.kind = UrdfCollision::Kind::kMesh;
  if (kind == "box") {
    out.kind = UrdfCollision::Kind::kBox;
    out.size = ReadTriple(shape, "size");
  }
  return out;
}

UrdfLink ReadLink(const tinyxml2::XMLElement* l) {
  UrdfLink link;
  link.name = l->Attribute("name") != nullptr ? l->Attribute("name") : "";
  for (const tinyxml2::XMLElement* c = l->FirstChildElement("collision"); c != nullptr;
       c = c->NextSiblingElement("collision")) {
    link.collisions.push_back(ReadCollision(c));
  }
  const tinyxml2::XMLElement* inertial = l->FirstChildElement("inertial");
  if (inertial == nullptr) return link;
  const Eigen::Isometry3d X_LI = ReadOrigin(inertial);
  link.mass = ReadDouble(inertial->FirstChildElement("mass"), "value");
  link.com_L = X_LI.translation();
  const tinyxml2::XMLElement* i = inertial->FirstChildElement("inertia");
  Eigen::Matrix3d I;
  I << ReadDouble(i, "ixx"), ReadDouble(i, "ixy"), ReadDouble(i, "ixz"), ReadDouble(i, "ixy"),
      ReadDouble(i, "iyy"), ReadDouble(i, "iyz"), ReadDouble(i, "ixz"), ReadDouble(i, "iyz"),
      ReadDouble(i, "izz");
  link.inertia_L = X_LI.linear() * I * X_LI.linear().transpose();
  return link;
}

std::string ChildName(const tinyxml2::XMLElement* j, const char* element) {
  const tinyxml2::XMLElement* e = j->FirstChildElement(element);
  const char* text =
      e != nullptr ? e->Attribute(element == std::string("mimic") ? "joint" : "link") : nullptr;
  return text != nullptr ? text : "";
}

}  // namespace

UrdfGeometry ReadUrdfGeometry(const std::string& path) {
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) {
    throw std::runtime_error(path + ": cannot read the URDF: " + doc.ErrorStr());
  }
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) throw std::runtime_error(path + ": no <robot> element");
  UrdfGeometry out;
  out.robot_name = robot->Attribute("name") != nullptr ? robot->Attribute("name") : "robot";
  for (const tinyxml2::XMLElement* l = robot->FirstChildElement("link"); l != nullptr;
       l = l->NextSiblingElement("link")) {
    UrdfLink link = ReadLink(l);
    out.links[link.name] = link;
  }
  for (const tinyxml2::XMLElement* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    UrdfJoint joint;
    joint.name = j->Attribute("name") != nullptr ? j->Attribute("name") : "";
    joint.type = j->Attribute("type") != nullptr ? j->Attribute("type") : "";
    joint.parent = ChildName(j, "parent");
    joint.child = ChildName(j, "child");
    joint.mimic_source = ChildName(j, "mimic");
    joint.X_PJ = ReadOrigin(j);
    out.joints.push_back(joint);
  }
  return out;
}

}  // namespace rwbc::tools
