#include <chrono>
#include <string>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/distributed/launcher.h"
#include "support/catch.h"

using namespace flexmap::dist;

namespace {

std::vector<char*> argv_of(std::vector<std::string>& args) {
  std::vector<char*> v;
  for (auto& a : args) v.push_back(a.data());
  v.push_back(nullptr);
  return v;
}

}  // namespace

TEST_CASE("the --nproc option is found and removed", "[distributed][launcher]") {
  std::vector<std::string> a = {"flexmap_train", "--config", "c.yaml", "--nproc", "4", "--no-eval"};
  auto v = argv_of(a);
  CHECK(find_nproc(static_cast<int>(a.size()), v.data()) == 4);
  CHECK(without_nproc(static_cast<int>(a.size()), v.data()) ==
        std::vector<std::string>{"flexmap_train", "--config", "c.yaml", "--no-eval"});
  std::vector<std::string> b = {"flexmap_train", "--nproc=2", "--config", "c.yaml"};
  auto w = argv_of(b);
  CHECK(find_nproc(static_cast<int>(b.size()), w.data()) == 2);
  CHECK(without_nproc(static_cast<int>(b.size()), w.data()) ==
        std::vector<std::string>{"flexmap_train", "--config", "c.yaml"});
  std::vector<std::string> none = {"flexmap_train", "--config", "c.yaml"};
  auto x = argv_of(none);
  CHECK_FALSE(find_nproc(static_cast<int>(none.size()), x.data()).has_value());
  for (const std::string bad : {"0", "x", "2000", "-1", ""}) {
    std::vector<std::string> c = {"flexmap_train", "--nproc", bad};
    auto y = argv_of(c);
    CHECK_THROWS_WITH(find_nproc(static_cast<int>(c.size()), y.data()),
                      "--nproc " + bad + ": expected a number of processes in [1, 1024]");
  }
  std::vector<std::string> last = {"flexmap_train", "--nproc"};
  auto z = argv_of(last);
  CHECK_THROWS_WITH(find_nproc(2, z.data()), "--nproc: missing value");
}

TEST_CASE("the launcher runs its ranks with torchrun's variables and fails as a whole", "[distributed][launcher]") {
  LaunchSettings o;
  o.nproc = 3;
  o.program = "/bin/sh";
  // Every rank checks its variables and exits 0.
  CHECK(
      launch_local(o, {"sh", "-c",
                       "test \"$WORLD_SIZE\" = 3 && test \"$LOCAL_WORLD_SIZE\" = 3 && test \"$RANK\" = \"$LOCAL_RANK\" "
                       "&& test \"$MASTER_ADDR\" = 127.0.0.1 && test -n \"$MASTER_PORT\" "
                       "&& test \"$TORCHELASTIC_USE_AGENT_STORE\" = True && test -n \"$OMP_NUM_THREADS\""}) == 0);
  // Rank 1 fails with 3: the others (sleeping) get SIGTERM and the launch returns 3 at once.
  const auto start = std::chrono::steady_clock::now();
  CHECK(launch_local(o, {"sh", "-c", "if [ \"$RANK\" = 1 ]; then exit 3; fi; exec sleep 60"}) == 3);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(20));
  // A rank killed by a signal: 128 + the signal.
  CHECK(launch_local(o, {"sh", "-c", "if [ \"$RANK\" = 2 ]; then kill -9 $$; fi; exec sleep 60"}) == 128 + 9);
  // Ranks that ignore SIGTERM are killed after the grace period.
  o.grace_s = 1;
  CHECK(launch_local(o, {"sh", "-c", "trap '' TERM; if [ \"$RANK\" = 0 ]; then exit 5; fi; exec sleep 60"}) == 5);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(40));
}
