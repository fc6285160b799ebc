#pragma once
// Test support for tests/sim: an mjModel + mjData loaded from an MJCF string written to a
// temporary file (MuJoCo 2.2.2 loads only from files). Shared by camera_test and dirt_test.
#include <catch2/catch.hpp>

#include <mujoco/mujoco.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace tec::test {

struct InlineMjcf {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  explicit InlineMjcf(const std::string& xml) {
    static int counter = 0;
    const auto path = std::filesystem::temp_directory_path() /
                      ("tec_sim_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".xml");
    std::ofstream(path) << xml;
    char err[1000] = "";
    m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
    std::filesystem::remove(path);
    if (!m) FAIL("MJCF did not load: " << err);
    d = mj_makeData(m);
    mj_forward(m, d);
  }
  ~InlineMjcf() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  InlineMjcf(const InlineMjcf&) = delete;
  InlineMjcf& operator=(const InlineMjcf&) = delete;
  int id(mjtObj type, const char* name) const { return mj_name2id(m, type, name); }
};

}  // namespace tec::test
