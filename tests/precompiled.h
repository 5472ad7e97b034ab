// The third-party headers that most test sources parse (GoogleTest, gRPC, protobuf, abseil,
// Eigen, the standard library) and the messages generated from proto/, precompiled once for every
// test binary of a clang build: the sanitizer builds (tests/CMakeLists.txt coevo_test_pch).
// Parsing them took about half of a test source's compile time there
// (tests/api/service/service_test.cc: 7.1 s, of which 4.3 s in its headers; 3.9 s with them
// precompiled). Of coevo's own code only the generated messages are here: a change to a .proto
// rebuilds every test source of such a build, a change to any other file of coevo none of it.
// Each test includes what it uses, and compiles the same without it (the GCC build).
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <google/protobuf/message.h>
#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "coevo/v1/experiment.pb.h"
#include "coevo/v1/optimizer.pb.h"
#include "coevo/v1/robot.pb.h"
#include "coevo/v1/service.grpc.pb.h"
#include "coevo/v1/service.pb.h"
#include "coevo/v1/sim.pb.h"
