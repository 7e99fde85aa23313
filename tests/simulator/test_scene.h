#pragma once

// Builds a throw-away scene for simulator tests: the real robot (robot.xml, copied
// next to it so MuJoCo's relative <include> resolves) plus test-specific world XML.

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "simulator/world.h"

namespace vsgrasp::sim::test {

/// Writes <tmpdir>/scene.xml = header + <include robot.xml> + worldbody_xml and
/// returns its path. `visual_xml` goes inside <visual>.
inline std::string WriteTestScene(const std::string& worldbody_xml,
                                  const std::string& visual_xml =
                                      "<global offwidth=\"800\" offheight=\"600\"/>"
                                      "<quality shadowsize=\"0\" offsamples=\"4\"/>",
                                  const std::string& asset_xml = "") {
  char dir_template[] = "/tmp/vsgrasp_sim_test_XXXXXX";
  const char* dir = mkdtemp(dir_template);
  if (dir == nullptr) throw std::runtime_error("mkdtemp failed");
  std::ifstream robot_in(World::ModelsDirectory() + "/robot.xml");
  std::stringstream robot;
  robot << robot_in.rdbuf();
  std::ofstream(std::string(dir) + "/robot.xml") << robot.str();
  const std::string path = std::string(dir) + "/scene.xml";
  std::ofstream(path)
      << "<mujoco model=\"test\">\n"
      << "<compiler angle=\"radian\" autolimits=\"true\"/>\n"
      << "<option timestep=\"0.002\" cone=\"elliptic\" impratio=\"5\" jacobian=\"sparse\"/>\n"
      << "<visual>" << visual_xml << "</visual>\n"
      << "<asset>" << asset_xml << "</asset>\n"
      << "<include file=\"robot.xml\"/>\n"
      << "<worldbody>\n"
      << worldbody_xml << "\n</worldbody>\n</mujoco>\n";
  return path;
}

}  // namespace vsgrasp::sim::test
