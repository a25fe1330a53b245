#include <thread>

#include "flexmap/core/error.h"
#include "flexmap/geometry/geos_context.h"
#include "support/catch.h"

using namespace flexmap::geometry;

TEST_CASE("GEOS errors become flexmap::Error with the GEOS message", "[geometry][geos]") {
  GeosContext ctx;
  // A LinearRing needs 0 or >= 4 points: GEOS reports the error through the handler.
  GEOSCoordSequence* seq = GEOSCoordSeq_create_r(ctx.handle(), 2, 2);
  REQUIRE(seq != nullptr);
  GEOSCoordSeq_setXY_r(ctx.handle(), seq, 0, 0.0, 0.0);
  GEOSCoordSeq_setXY_r(ctx.handle(), seq, 1, 1.0, 0.0);
  GEOSGeometry* bad = GEOSGeom_createLinearRing_r(ctx.handle(), seq);
  try {
    ctx.own(bad, "createLinearRing");
    FAIL("expected flexmap::Error");
  } catch (const flexmap::Error& e) {
    CHECK(e.kind() == flexmap::ErrorKind::kRuntime);
    CHECK_THAT(e.what(), Catch::Contains("GEOS createLinearRing") && Catch::Contains("LinearRing"));
  }
  CHECK_FALSE(ctx.last_error().empty());
  CHECK_THROWS_AS(ctx.check_predicate(2, "isValid"), flexmap::Error);
  CHECK(ctx.check_predicate(1, "isValid") == 1);
  CHECK_THROWS_AS(ctx.check_status(0, "getSize"), flexmap::Error);
}

TEST_CASE("owned geometries are released by their context", "[geometry][geos]") {
  GeosContext ctx;
  GeomPtr g = ctx.own(GEOSGeom_createRectangle_r(ctx.handle(), 0, 0, 2, 3), "createRectangle");
  double area = 0;
  ctx.check_status(GEOSArea_r(ctx.handle(), g.get(), &area), "Area");
  CHECK(area == Approx(6.0).margin(1e-12));
  g.reset();  // destroyed with GEOSGeom_destroy_r; ASan builds catch leaks and double frees
}

TEST_CASE("each thread has its own context", "[geometry][geos]") {
  const GeosContext* here = &thread_geos_context();
  CHECK(here == &thread_geos_context());
  const GeosContext* there = nullptr;
  std::thread t([&] { there = &thread_geos_context(); });
  t.join();
  CHECK(there != nullptr);
  CHECK(there != here);
}
