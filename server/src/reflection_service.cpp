#include "reflection_service.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <unordered_map>
#include <unordered_set>

#include "grpc/reflection/v1/reflection.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"

// Defined by the generated muons_descriptors.cpp.
extern const unsigned char muons_descriptor_set[];
extern const std::size_t muons_descriptor_set_size;

namespace muons::server {
namespace {

namespace pb = google::protobuf;

// The descriptor set with comments embedded at build time (proto/CMakeLists.txt).
const std::unordered_map<std::string, std::string>& documented_files() {
  static const auto files = [] {
    pb::FileDescriptorSet set;
    set.ParseFromArray(muons_descriptor_set, static_cast<int>(muons_descriptor_set_size));
    std::unordered_map<std::string, std::string> out;
    for (const auto& f : set.file()) out[f.name()] = f.SerializeAsString();
    return out;
  }();
  return files;
}

template <class Svc, class Req, class Resp>
class Reflection final : public Svc::Service {
 public:
  Reflection(std::vector<std::string> names, AuthCheck auth) : names_(std::move(names)), auth_(std::move(auth)) {}

  grpc::Status ServerReflectionInfo(grpc::ServerContext* ctx, grpc::ServerReaderWriter<Resp, Req>* stream) override {
    if (grpc::Status s = auth_(ctx); !s.ok()) return s;
    const pb::DescriptorPool* pool = pb::DescriptorPool::generated_pool();
    Req req;
    while (stream->Read(&req)) {
      Resp resp;
      resp.set_valid_host(req.host());
      *resp.mutable_original_request() = req;
      const pb::FileDescriptor* file = nullptr;
      std::string missing;
      switch (req.message_request_case()) {
        case Req::kListServices:
          for (const auto& n : names_) resp.mutable_list_services_response()->add_service()->set_name(n);
          break;
        case Req::kFileByFilename:
          file = pool->FindFileByName(req.file_by_filename());
          if (!file) missing = "file " + req.file_by_filename();
          break;
        case Req::kFileContainingSymbol:
          file = pool->FindFileContainingSymbol(req.file_containing_symbol());
          if (!file) missing = "symbol " + req.file_containing_symbol();
          break;
        case Req::kFileContainingExtension: {
          const auto& e = req.file_containing_extension();
          const pb::Descriptor* type = pool->FindMessageTypeByName(e.containing_type());
          const pb::FieldDescriptor* ext = type ? pool->FindExtensionByNumber(type, e.extension_number()) : nullptr;
          if (ext) file = ext->file();
          else missing = "extension " + std::to_string(e.extension_number()) + " of " + e.containing_type();
          break;
        }
        case Req::kAllExtensionNumbersOfType: {
          const pb::Descriptor* type = pool->FindMessageTypeByName(req.all_extension_numbers_of_type());
          if (!type) {
            missing = "type " + req.all_extension_numbers_of_type();
            break;
          }
          std::vector<const pb::FieldDescriptor*> exts;
          pool->FindAllExtensions(type, &exts);
          auto* r = resp.mutable_all_extension_numbers_response();
          r->set_base_type_name(type->full_name());
          for (const auto* e : exts) r->add_extension_number(e->number());
          break;
        }
        default:
          resp.mutable_error_response()->set_error_code(grpc::StatusCode::UNIMPLEMENTED);
          resp.mutable_error_response()->set_error_message("unknown reflection request");
      }
      if (!missing.empty()) {
        resp.mutable_error_response()->set_error_code(grpc::StatusCode::NOT_FOUND);
        resp.mutable_error_response()->set_error_message(missing + " not found");
      } else if (file) {
        std::unordered_set<std::string> seen;
        add_file(file, seen, resp.mutable_file_descriptor_response());
      }
      if (!stream->Write(resp)) break;
    }
    return grpc::Status::OK;
  }

 private:
  // The file first, then every file it depends on, each once.
  template <class FileResp>
  static void add_file(const pb::FileDescriptor* f, std::unordered_set<std::string>& seen, FileResp* out) {
    if (!seen.insert(f->name()).second) return;
    const auto& documented = documented_files();
    if (auto it = documented.find(f->name()); it != documented.end()) {
      out->add_file_descriptor_proto(it->second);
    } else {
      pb::FileDescriptorProto proto;
      f->CopyTo(&proto);
      out->add_file_descriptor_proto(proto.SerializeAsString());
    }
    for (int i = 0; i < f->dependency_count(); ++i) add_file(f->dependency(i), seen, out);
  }

  std::vector<std::string> names_;
  AuthCheck auth_;
};

}  // namespace

std::vector<std::unique_ptr<grpc::Service>> make_reflection_services(std::vector<std::string> names, AuthCheck auth) {
  names.push_back("grpc.reflection.v1.ServerReflection");
  names.push_back("grpc.reflection.v1alpha.ServerReflection");
  namespace v1 = grpc::reflection::v1;
  namespace v1a = grpc::reflection::v1alpha;
  std::vector<std::unique_ptr<grpc::Service>> out;
  out.push_back(std::make_unique<Reflection<v1::ServerReflection, v1::ServerReflectionRequest, v1::ServerReflectionResponse>>(names, auth));
  out.push_back(std::make_unique<Reflection<v1a::ServerReflection, v1a::ServerReflectionRequest, v1a::ServerReflectionResponse>>(names, auth));
  return out;
}

}  // namespace muons::server
