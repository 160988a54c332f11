// MuJoCo fixtures shared by the simulator's tests and micro-benchmarks (bench/micro includes
// this folder). Not a unit under test.
#pragma once

#include <mujoco/mujoco.h>

#include <string>

#include "twist/sim/mujoco_util.h"

namespace twist::test {

// A model compiled from an MJCF string through MuJoCo's in-memory file system, with its data
// after mj_forward. Throws InputError with MuJoCo's message when the text does not compile.
struct MjScene {
  sim::ModelPtr model;
  sim::DataPtr data;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  explicit MjScene(const std::string& xml)
      : model(sim::load_mjcf_string(xml, "scene.xml")), data(sim::make_data(model.get())), m(model.get()),
        d(data.get()) {
    mj_forward(m, d);
  }
  int body(const char* name) const { return mj_name2id(m, mjOBJ_BODY, name); }
  int geom(const char* name) const { return mj_name2id(m, mjOBJ_GEOM, name); }
};

}  // namespace twist::test
