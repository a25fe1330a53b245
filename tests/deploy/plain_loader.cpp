// A C++ program that links only libtorch (no library of this project): loads an exported FlexMap
// with torch::jit::load, runs it on seeded random images and prints the output shapes and sums.
//   plain_loader MODEL S H W SEED
#include <cstdio>
#include <cstdlib>

#include <torch/script.h>

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: plain_loader MODEL S H W SEED\n");
    return 2;
  }
  try {
    torch::jit::Module module = torch::jit::load(argv[1]);
    module.eval();
    torch::manual_seed(std::atoll(argv[5]));
    const auto images = torch::rand({1, std::atoll(argv[2]), 3, std::atoll(argv[3]), std::atoll(argv[4])});
    torch::NoGradGuard no_grad;
    const auto out = module.forward({images}).toTuple();
    const auto scores = out->elements()[0].toTensor(), labels = out->elements()[1].toTensor(),
               points = out->elements()[2].toTensor();
    std::printf("scores %s sum %.9g\nlabels %s sum %lld\npoints %s sum %.9g\n", c10::str(scores.sizes()).c_str(),
                scores.sum().item<double>(), c10::str(labels.sizes()).c_str(),
                static_cast<long long>(labels.sum().item<int64_t>()), c10::str(points.sizes()).c_str(),
                points.sum().item<double>());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plain_loader: %s\n", e.what());
    return 1;
  }
  return 0;
}
