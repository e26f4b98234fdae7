#include "methods/model_reader.h"

#include "appearance/model_file.h"
#include "methods/registry.h"

namespace lumitree {
namespace {

AppearanceReader RegisteredReader(Method id) {
  const MethodEntry* m = FindMethod(id);
  return m ? m->read : nullptr;
}

}  // namespace

Result<Model> ReadModel(const std::filesystem::path& path) {
  return ReadModel(path, RegisteredReader);
}

Result<Model> DecodeModel(std::string_view bytes, const std::string& name) {
  return DecodeModel(bytes, name, RegisteredReader);
}

Result<ModelPart> DecodeModelPart(std::string_view bytes, const std::string& name) {
  return DecodeModelPart(bytes, name, RegisteredReader);
}

}  // namespace lumitree
