#ifndef COEVO_IO_FINITE_H_
#define COEVO_IO_FINITE_H_

#include <string>

#include <google/protobuf/message.h>

#include "absl/status/status.h"

namespace coevo::io {

// The first double or float of `message` (nested and repeated fields included) that is not finite,
// as "PATH.field.sub[2]: nan is not a finite number"; OK when there is none. Every message read
// from a request or a file goes through it before a number of it is used or stored.
absl::Status CheckFinite(const google::protobuf::Message& message, const std::string& path);

}  // namespace coevo::io

#endif  // COEVO_IO_FINITE_H_
