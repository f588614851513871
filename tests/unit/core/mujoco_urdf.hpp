#pragma once
// Loads a URDF into MuJoCo for use as a test oracle (and in the benchmarks): <visual> and
// <collision> elements are stripped, since their meshes are not shipped, and the model gets
// no contacts, joint damping or armature so that M and the bias forces are the rigid-body ones.
// Every <inertial> is first rewritten in its principal axes (diagonal tensor, rotated origin):
// MuJoCo diagonalises inertias with an iterative solver (mju_eig3) whose residual reached
// 1.5e-8 relative on the Panda; with diagonal input both sides see the same exact inertia.
// The rewritten text (urdf_text()) is what our model must load for the comparison.

#include <mujoco/mujoco.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace rwbc::test {

class MujocoModel {
 public:
  explicit MujocoModel(const std::string& urdf_path) {
    std::ifstream in(urdf_path);
    if (!in) {
      error_ = "cannot open " + urdf_path;
      return;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    std::string xml = PrincipalAxes(ss.str());
    urdf_text_ = xml;
    xml = std::regex_replace(xml, std::regex(R"(<visual[\s\S]*?</visual>)"), "");
    xml = std::regex_replace(xml, std::regex(R"(<collision[\s\S]*?</collision>)"), "");
    xml = std::regex_replace(xml, std::regex(R"(<collision[^>]*/>)"), "");
    xml = std::regex_replace(xml, std::regex(R"(<dynamics[^>]*/>)"), "");
    char path[] = "/tmp/rwbc_mujoco_XXXXXX.urdf";
    const int fd = mkstemps(path, 5);
    if (fd < 0) {
      error_ = "cannot create a temporary file";
      return;
    }
    const ssize_t written = write(fd, xml.data(), xml.size());
    close(fd);
    if (written != static_cast<ssize_t>(xml.size())) {
      error_ = "cannot write a temporary file";
      std::remove(path);
      return;
    }
    char err[1000] = "";
    model_ = mj_loadXML(path, nullptr, err, sizeof(err));
    std::remove(path);
    if (model_ == nullptr) {
      error_ = err;
      return;
    }
    for (int i = 0; i < model_->nv; ++i) {
      model_->dof_armature[i] = 0.0;
      model_->dof_damping[i] = 0.0;
    }
    model_->opt.disableflags |= mjDSBL_CONTACT;
    data_ = mj_makeData(model_);
  }
  ~MujocoModel() {
    if (data_ != nullptr) mj_deleteData(data_);
    if (model_ != nullptr) mj_deleteModel(model_);
  }
  MujocoModel(const MujocoModel&) = delete;
  MujocoModel& operator=(const MujocoModel&) = delete;

  [[nodiscard]] const std::string& urdf_text() const { return urdf_text_; }
  [[nodiscard]] bool ok() const { return model_ != nullptr; }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] mjModel* model() const { return model_; }
  [[nodiscard]] mjData* data() const { return data_; }

 private:
  static std::string PrincipalAxes(const std::string& xml) {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) return xml;
    tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
    if (robot == nullptr) return xml;
    for (auto* link = robot->FirstChildElement("link"); link != nullptr;
         link = link->NextSiblingElement("link")) {
      tinyxml2::XMLElement* inertial = link->FirstChildElement("inertial");
      if (inertial == nullptr) continue;
      tinyxml2::XMLElement* inertia = inertial->FirstChildElement("inertia");
      if (inertia == nullptr) continue;
      auto get = [&](const char* n) { return inertia->DoubleAttribute(n, 0.0); };
      Eigen::Matrix3d I;
      I << get("ixx"), get("ixy"), get("ixz"), get("ixy"), get("iyy"), get("iyz"), get("ixz"),
          get("iyz"), get("izz");
      Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
      tinyxml2::XMLElement* origin = inertial->FirstChildElement("origin");
      if (origin != nullptr) {
        std::istringstream(origin->Attribute("xyz") ? origin->Attribute("xyz") : "0 0 0") >>
            xyz.x() >> xyz.y() >> xyz.z();
        std::istringstream(origin->Attribute("rpy") ? origin->Attribute("rpy") : "0 0 0") >>
            rpy.x() >> rpy.y() >> rpy.z();
      } else {
        origin = doc.NewElement("origin");
        inertial->InsertFirstChild(origin);
      }
      const Eigen::Matrix3d R0 = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
      Eigen::Matrix3d V = eig.eigenvectors();
      if (V.determinant() < 0) V.col(2) *= -1.0;
      const Eigen::Matrix3d R = R0 * V;
      // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
      const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
      const double roll = std::atan2(R(2, 1), R(2, 2));
      const double yaw = std::atan2(R(1, 0), R(0, 0));
      char buf[200];
      std::snprintf(buf, sizeof(buf), "%.17g %.17g %.17g", xyz.x(), xyz.y(), xyz.z());
      origin->SetAttribute("xyz", buf);
      std::snprintf(buf, sizeof(buf), "%.17g %.17g %.17g", roll, pitch, yaw);
      origin->SetAttribute("rpy", buf);
      const Eigen::Vector3d d = eig.eigenvalues();
      inertia->SetAttribute("ixx", d(0));
      inertia->SetAttribute("iyy", d(1));
      inertia->SetAttribute("izz", d(2));
      inertia->SetAttribute("ixy", 0.0);
      inertia->SetAttribute("ixz", 0.0);
      inertia->SetAttribute("iyz", 0.0);
    }
    tinyxml2::XMLPrinter printer;
    doc.Print(&printer);
    return printer.CStr();
  }

  std::string urdf_text_;
  mjModel* model_{nullptr};
  mjData* data_{nullptr};
  std::string error_;
};

}  // namespace rwbc::test
