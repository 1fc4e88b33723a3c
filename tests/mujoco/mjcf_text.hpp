// A MuJoCo model loaded from MJCF text in a test (MuJoCo 2.2 reads text through a virtual
// file), with its data; a load error is a test failure.
#pragma once

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstring>
#include <string>

namespace mcpc::testing {

struct LoadedMjcf {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  explicit LoadedMjcf(const std::string& xml) {
    mjVFS vfs;
    mj_defaultVFS(&vfs);
    const int size = static_cast<int>(xml.size());
    EXPECT_EQ(mj_makeEmptyFileVFS(&vfs, "robot.xml", size), 0);
    std::memcpy(vfs.filedata[mj_findFileVFS(&vfs, "robot.xml")], xml.data(), xml.size());
    char error[1000] = "";
    m = mj_loadXML("robot.xml", &vfs, error, sizeof(error));
    mj_deleteVFS(&vfs);
    if (m == nullptr) ADD_FAILURE() << error;
    if (m) d = mj_makeData(m);
  }
  LoadedMjcf(const LoadedMjcf&) = delete;
  LoadedMjcf& operator=(const LoadedMjcf&) = delete;
  ~LoadedMjcf() {
    mj_deleteData(d);
    mj_deleteModel(m);
  }
};

}  // namespace mcpc::testing
