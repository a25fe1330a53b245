#include "flexmap/geometry/geos_context.h"

#include "flexmap/core/error.h"

namespace flexmap::geometry {

GeosContext::GeosContext() {
  handle_ = GEOS_init_r();
  if (handle_ == nullptr) throw runtime_error("GEOS", "GEOS_init_r failed");
  GEOSContext_setErrorMessageHandler_r(handle_, &GeosContext::on_error, this);
}

GeosContext::~GeosContext() {
  if (handle_ != nullptr) GEOS_finish_r(handle_);
}

void GeosContext::on_error(const char* message, void* userdata) {
  // Called from inside GEOS: store the message only (throwing through C frames is not allowed).
  auto* self = static_cast<GeosContext*>(userdata);
  self->last_error_ = message != nullptr ? message : "unknown error";
}

void GeosContext::fail(const std::string& op) const {
  throw runtime_error("GEOS " + op, last_error_.empty() ? "failed without a message" : last_error_);
}

GeomPtr GeosContext::own(GEOSGeometry* g, const std::string& op) const {
  if (g == nullptr) fail(op);
  return GeomPtr(g, GeomDeleter{handle_});
}

char GeosContext::check_predicate(char value, const std::string& op) const {
  if (value == 2) fail(op);
  return value;
}

void GeosContext::check_status(int status, const std::string& op) const {
  if (status == 0) fail(op);
}

GeosContext& thread_geos_context() {
  thread_local GeosContext context;
  return context;
}

}  // namespace flexmap::geometry
