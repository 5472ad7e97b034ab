#include "io/finite.h"

#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"

namespace coevo::io {

absl::Status CheckFinite(const google::protobuf::Message& message, const std::string& path) {
  using google::protobuf::FieldDescriptor;
  const google::protobuf::Reflection* reflection = message.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection->ListFields(message, &fields);
  for (const FieldDescriptor* field : fields) {
    const std::string name = absl::StrCat(path, ".", field->name());
    const int count = field->is_repeated() ? reflection->FieldSize(message, field) : 1;
    for (int i = 0; i < count; ++i) {
      const std::string at = field->is_repeated() ? absl::StrCat(name, "[", i, "]") : name;
      double value = 0;
      switch (field->cpp_type()) {
        case FieldDescriptor::CPPTYPE_DOUBLE:
          value = field->is_repeated() ? reflection->GetRepeatedDouble(message, field, i)
                                       : reflection->GetDouble(message, field);
          break;
        case FieldDescriptor::CPPTYPE_FLOAT:
          value = field->is_repeated() ? reflection->GetRepeatedFloat(message, field, i)
                                       : reflection->GetFloat(message, field);
          break;
        case FieldDescriptor::CPPTYPE_MESSAGE: {
          const google::protobuf::Message& nested = field->is_repeated()
                                                        ? reflection->GetRepeatedMessage(message, field, i)
                                                        : reflection->GetMessage(message, field);
          if (absl::Status s = CheckFinite(nested, at); !s.ok()) return s;
          continue;
        }
        default: continue;
      }
      if (!std::isfinite(value)) {
        return absl::InvalidArgumentError(absl::StrCat(at, ": ", value, " is not a finite number"));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace coevo::io
