#pragma once
// RAII around the reentrant GEOS C API (geos_c.h, *_r functions). A GeosContext owns one
// GEOSContextHandle_t; a context must not be shared between threads at the same time, so each
// thread uses its own (thread_geos_context()). GEOS reports errors through a message handler and
// a null / exception return value; check() turns those into flexmap::Error (kRuntime) that carries
// the GEOS message.
#include <memory>
#include <string>

#include <geos_c.h>

namespace flexmap::geometry {

// Deletes a GEOSGeometry with the context that created it.
struct GeomDeleter {
  GEOSContextHandle_t handle = nullptr;
  void operator()(GEOSGeometry* g) const noexcept {
    if (g != nullptr && handle != nullptr) GEOSGeom_destroy_r(handle, g);
  }
};
using GeomPtr = std::unique_ptr<GEOSGeometry, GeomDeleter>;

class GeosContext {
 public:
  GeosContext();
  ~GeosContext();
  GeosContext(const GeosContext&) = delete;
  GeosContext& operator=(const GeosContext&) = delete;

  GEOSContextHandle_t handle() const noexcept { return handle_; }

  // Takes ownership of a GEOS result; throws flexmap::Error("GEOS <op>: <message>") when it is null.
  GeomPtr own(GEOSGeometry* g, const std::string& op) const;
  // Throws when a GEOS predicate / int-returning call reported an exception (the value 2 for
  // predicates, 0 for calls that return 1 on success); returns `value` otherwise.
  char check_predicate(char value, const std::string& op) const;
  void check_status(int status, const std::string& op) const;

  // The last error message GEOS sent to this context ("" when none yet).
  const std::string& last_error() const noexcept { return last_error_; }

 private:
  static void on_error(const char* message, void* userdata);
  [[noreturn]] void fail(const std::string& op) const;

  GEOSContextHandle_t handle_ = nullptr;
  std::string last_error_;
};

// This thread's context, created on first use and destroyed when the thread ends.
GeosContext& thread_geos_context();

}  // namespace flexmap::geometry
