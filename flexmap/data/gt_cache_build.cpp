#include "flexmap/data/gt_cache_build.h"

#include <atomic>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>

#include <spdlog/spdlog.h>

#include "flexmap/core/progress.h"

namespace flexmap::data {

GtCache build_gt_cache(int64_t num_samples, const std::vector<std::vector<int64_t>>& groups, const OpenGroup& open,
                       int threads, bool show_progress, const std::string& label) {
  ProgressSettings po;
  po.unit = "samples";
  Progress progress(label, num_samples, po);
  if (!show_progress) progress.set_sink([](const std::string&, bool) {});
  std::vector<std::vector<geometry::MapElement>> elements(static_cast<size_t>(num_samples));
  std::atomic<int64_t> done{0};
  for (size_t g = 0; g < groups.size(); ++g) {
    const std::vector<int64_t>& samples = groups[g];
    const SampleElements sample_elements = open(g);
    std::atomic<size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    // Every thread takes samples until none is left; the calling thread also draws the progress.
    auto work = [&](bool draw) {
      for (size_t k; (k = next.fetch_add(1)) < samples.size();) {
        try {
          elements[static_cast<size_t>(samples[k])] = sample_elements(samples[k]);
        } catch (...) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = std::current_exception();
          next = samples.size();
        }
        ++done;
        if (draw) progress.set_done(done.load());
      }
    };
    std::vector<std::thread> pool;
    try {
      for (int t = 1; t < threads; ++t) pool.emplace_back(work, false);
    } catch (const std::system_error&) {
      // Fewer threads than asked for: the ones started and this one do the work.
    }
    work(true);
    for (auto& t : pool) t.join();
    progress.set_done(done.load());
    if (error) std::rethrow_exception(error);
  }
  progress.finish();
  GtCache cache;
  for (const auto& e : elements) cache.add(e);
  return cache;
}

GtCache load_or_build_gt_cache(const std::string& path, const GtCacheStamp& stamp, int64_t num_samples,
                               const std::function<GtCache()>& build) {
  std::string why;
  if (auto cache = GtCache::read(path, stamp, why)) {
    if (cache->size() == num_samples) return std::move(*cache);
    why = "holds " + std::to_string(cache->size()) + " samples, the split has " + std::to_string(num_samples);
  }
  spdlog::info("{}: {}; building it ({} samples)", path, why, num_samples);
  GtCache cache = build();
  cache.write(path, stamp);
  return cache;
}

}  // namespace flexmap::data
