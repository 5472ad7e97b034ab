#include "model/builtin_robots.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace coevo::model {
namespace {

// Faces, as in geometry.h (+Z, face 3, is not used: no built-in robot grows upwards).
constexpr int kPlusX = 1, kPlusY = 2, kMinusX = 4, kMinusY = 5, kMinusZ = 6;

int Opposite(int face) { return face <= 3 ? face + 3 : face - 3; }

class Builder {
 public:
  explicit Builder(std::string name) { robot_.name = std::move(name); Add(); }
  // A new module on `face` of module `parent`, mated by its opposite face.
  int Attach(int parent, int face, int orientation = 0) {
    const int m = Add();
    robot_.connections.push_back({parent, face, m, Opposite(face), orientation});
    return m;
  }
  // A straight run of `length` modules leaving `parent` through `face`; returns the last.
  int Run(int parent, int face, int length, int orientation = 0) {
    for (int i = 0; i < length; ++i) parent = Attach(parent, face, orientation);
    return parent;
  }
  Robot Take() && { return std::move(robot_); }

 private:
  int Add() {
    robot_.joints.push_back(JointAngles{});
    return robot_.module_count() - 1;
  }
  Robot robot_;
};

Robot Worm5() {
  Builder b("worm5");
  b.Run(0, kPlusX, 4);
  return std::move(b).Take();
}

Robot Linear7() {
  // Each module turned a quarter turn about the chain against the previous one, so that the
  // internal axes alternate as in a Molecube snake.
  Builder b("linear7");
  b.Run(0, kPlusX, 6, /*orientation=*/1);
  return std::move(b).Take();
}

Robot Quadruped16() {
  // Body of four modules along x; a leg at each end on both sides: one module out, two down.
  Builder b("quadruped16");
  const int tail = b.Run(0, kPlusX, 3);
  for (int hip : {0, tail}) {
    for (int side : {kPlusY, kMinusY}) b.Run(b.Attach(hip, side), kMinusZ, 2);
  }
  return std::move(b).Take();
}

Robot Spider17() {
  // A central module with four legs spread in a cross: two modules out, two down.
  Builder b("spider17");
  for (int side : {kPlusX, kPlusY, kMinusX, kMinusY}) b.Run(b.Run(0, side, 2), kMinusZ, 2);
  return std::move(b).Take();
}

struct Entry {
  const char* name;
  const char* description;
  Robot (*make)();
};
constexpr Entry kEntries[] = {
    {"worm5", "5 modules in a straight chain (Fig. 6a)", Worm5},
    {"linear7", "7 modules in a chain, each a quarter turn from the last (Fig. 7a)", Linear7},
    {"quadruped16", "4-module body, four legs of 3 modules standing (Fig. 8a)", Quadruped16},
    {"spider17", "1 central module, four spread legs of 4 modules (Fig. 9a)", Spider17},
};

}  // namespace

std::vector<BuiltinRobotInfo> BuiltinRobots() {
  std::vector<BuiltinRobotInfo> out;
  for (const auto& e : kEntries) out.push_back({e.name, e.description, e.make().module_count()});
  return out;
}

absl::StatusOr<Robot> BuiltinRobot(std::string_view name) {
  std::vector<std::string> names;
  for (const auto& e : kEntries) {
    if (name == e.name) return e.make();
    names.push_back(e.name);
  }
  return absl::NotFoundError(absl::StrCat("robot: unknown built-in robot '", std::string(name),
                                          "' (known: ", absl::StrJoin(names, ", "), ")"));
}

}  // namespace coevo::model
