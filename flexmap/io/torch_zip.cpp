#include "flexmap/io/torch_zip.h"

#include <cstring>
#include <fstream>

#include <c10/util/strides.h>
#include <caffe2/serialize/inline_container.h>
#include <torch/torch.h>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "flexmap/io/pickle_reader.h"

namespace flexmap::io {
namespace {

namespace serialize = caffe2::serialize;

class TorchZipReader final : public StateDictReader {
 public:
  explicit TorchZipReader(std::string path) : path_(std::move(path)) {
    try {
      reader_ = std::make_unique<serialize::PyTorchStreamReader>(path_);
      if (reader_->hasRecord("byteorder")) {
        auto [bo, n] = reader_->getRecord("byteorder");
        if (std::string(static_cast<const char*>(bo.get()), n) != "little") {
          throw input_error(path_, "big-endian torch.save files are not supported");
        }
      }
      if (!reader_->hasRecord("data.pkl"))
        throw input_error(path_, "zip file without data.pkl: not a torch.save checkpoint");
      auto [pkl, size] = reader_->getRecord("data.pkl");
      for (auto& [key, ref] : parse_state_dict_pickle(static_cast<const char*>(pkl.get()), size, path_)) {
        infos_.push_back({key, ref.storage.dtype, ref.sizes});
        refs_.push_back(std::move(ref));
      }
    } catch (const c10::Error& e) {
      throw input_error(
          path_, std::string("not a readable torch.save zip (truncated or corrupt?): ") + e.what_without_backtrace());
    }
  }

  const std::vector<TensorInfo>& tensors() const override { return infos_; }
  const std::string& path() const override { return path_; }

  torch::Tensor load(size_t index) override {
    if (index >= refs_.size()) throw runtime_error(path_, "tensor index out of range");
    const TensorRef& t = refs_[index];
    const std::string& key = infos_[index].key;
    const int64_t elem = dtype_size(t.storage.dtype);
    std::shared_ptr<at::DataPtr> data;
    size_t bytes = 0;
    try {
      auto [ptr, size] = reader_->getRecord("data/" + t.storage.key);
      data = std::make_shared<at::DataPtr>(std::move(ptr));
      bytes = size;
    } catch (const c10::Error& e) {
      throw input_error(path_,
                        key + ": cannot read storage record data/" + t.storage.key + ": " + e.what_without_backtrace());
    }
    if (static_cast<int64_t>(bytes) < t.storage.numel * elem) {
      throw input_error(path_, key + ": storage record data/" + t.storage.key + " is shorter than its " +
                                   std::to_string(t.storage.numel) + " elements");
    }
    int64_t extent = t.offset + 1;  // last element index + 1
    int64_t numel = 1;
    for (size_t d = 0; d < t.sizes.size(); ++d) {
      if (t.sizes[d] < 0 || t.strides[d] < 0) throw input_error(path_, key + ": negative size or stride");
      numel *= t.sizes[d];
      extent += (t.sizes[d] - 1) * t.strides[d];
    }
    if (numel > 0 && (t.offset < 0 || extent > t.storage.numel)) {
      throw input_error(path_, key + ": tensor view exceeds its storage");
    }
    auto base = torch::from_blob(
        data->get(), {t.storage.numel}, [data](void*) {}, torch::TensorOptions(t.storage.dtype));
    auto view = base.as_strided(t.sizes, t.strides, t.offset);
    // A fresh tensor unless the view is exactly the whole storage (then it owns just that).
    if (view.is_contiguous() && numel == t.storage.numel) return view;
    return view.clone(torch::MemoryFormat::Contiguous);
  }

 private:
  std::string path_;
  std::unique_ptr<serialize::PyTorchStreamReader> reader_;
  std::vector<TensorInfo> infos_;
  std::vector<TensorRef> refs_;
};

// ---- pickler -------------------------------------------------------------------------------------

class Pickler {
 public:
  void op(char c) { out_ += c; }
  void global(const std::string& module, const std::string& name) { out_ += 'c' + module + '\n' + name + '\n'; }
  void str(const std::string& s) {
    op('X');
    const uint32_t n = static_cast<uint32_t>(s.size());
    out_.append(reinterpret_cast<const char*>(&n), 4);
    out_ += s;
  }
  void integer(int64_t v) {
    if (v >= 0 && v < 256) {
      op('K');
      out_ += static_cast<char>(v);
    } else if (v >= 0 && v < 65536) {
      op('M');
      const uint16_t u = static_cast<uint16_t>(v);
      out_.append(reinterpret_cast<const char*>(&u), 2);
    } else if (v >= INT32_MIN && v <= INT32_MAX) {
      op('J');
      const int32_t i = static_cast<int32_t>(v);
      out_.append(reinterpret_cast<const char*>(&i), 4);
    } else {
      op(static_cast<char>(0x8a));
      out_ += static_cast<char>(8);
      out_.append(reinterpret_cast<const char*>(&v), 8);
    }
  }
  void int_tuple(torch::IntArrayRef v) {
    op('(');
    for (const auto x : v) integer(x);
    op('t');
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

std::string storage_type_name(torch::Dtype dtype) {
  switch (dtype) {
    case torch::kFloat32:
      return "FloatStorage";
    case torch::kFloat64:
      return "DoubleStorage";
    case torch::kFloat16:
      return "HalfStorage";
    case torch::kBFloat16:
      return "BFloat16Storage";
    case torch::kInt64:
      return "LongStorage";
    case torch::kInt32:
      return "IntStorage";
    case torch::kInt16:
      return "ShortStorage";
    case torch::kInt8:
      return "CharStorage";
    case torch::kUInt8:
      return "ByteStorage";
    case torch::kBool:
      return "BoolStorage";
    default:
      throw runtime_error("save_torch_zip", std::string("unsupported dtype ") + c10::toString(dtype));
  }
}

std::string pickle_state_dict(const NamedTensors& tensors, bool ordered_dict) {
  Pickler p;
  p.op(static_cast<char>(0x80));
  p.op(2);
  if (ordered_dict) {
    p.global("collections", "OrderedDict");
    p.op(')');
    p.op('R');
  } else {
    p.op('}');
  }
  constexpr size_t kBatch = 1000;  // as Python's pickler: SETITEMS per 1000, SETITEM for a batch of one
  for (size_t start = 0; start < tensors.size(); start += kBatch) {
    const size_t n = std::min(kBatch, tensors.size() - start);
    if (n > 1) p.op('(');
    for (size_t i = start; i < start + n; ++i) {
      const auto& t = tensors[i].second;
      p.str(tensors[i].first);
      p.global("torch._utils", "_rebuild_tensor_v2");
      p.op('(');
      p.op('(');
      p.str("storage");
      p.global("torch", storage_type_name(t.scalar_type()));
      p.str(std::to_string(i));
      p.str("cpu");
      p.integer(t.numel());
      p.op('t');
      p.op('Q');
      p.integer(0);
      p.int_tuple(t.sizes());
      p.int_tuple(c10::contiguous_strides(t.sizes()));
      p.op(static_cast<char>(0x89));
      p.global("collections", "OrderedDict");
      p.op(')');
      p.op('R');
      p.op('t');
      p.op('R');
    }
    p.op(n > 1 ? 'u' : 's');
  }
  p.op('.');
  return std::move(p.bytes());
}

}  // namespace

bool is_zip_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[4] = {};
  return in.read(magic, 4) && std::memcmp(magic, "PK\x03\x04", 4) == 0;
}

std::unique_ptr<StateDictReader> open_torch_zip(const std::string& path) {
  return std::make_unique<TorchZipReader>(path);
}

void save_torch_zip(const std::string& path, const NamedTensors& tensors, bool ordered_dict) {
  const std::string pkl = pickle_state_dict(tensors, ordered_dict);
  write_file_atomic(path, [&](std::ostream& out) {
    try {
      // The writer function reports every byte as written: a short count makes libtorch's writer
      // throw, and again from its destructor, which ends the process. A failed stream (a full
      // disk) is caught after the last record instead (here and by write_file_atomic).
      serialize::PyTorchStreamWriter writer([&out](const void* buf, size_t n) -> size_t {
        if (out) out.write(static_cast<const char*>(buf), static_cast<std::streamsize>(n));
        return n;
      });
      writer.writeRecord("data.pkl", pkl.data(), pkl.size());
      writer.writeRecord("byteorder", "little", 6);
      for (size_t i = 0; i < tensors.size(); ++i) {
        const auto t = tensors[i].second.cpu().contiguous();
        writer.writeRecord("data/" + std::to_string(i), t.data_ptr(), t.numel() * t.element_size());
      }
      writer.writeEndOfFile();
      if (!out) throw runtime_error(path, "write failed (disk full?)");
    } catch (const c10::Error& e) {
      throw runtime_error(path, std::string("writing torch.save zip failed: ") + e.what_without_backtrace());
    }
  });
}

}  // namespace flexmap::io
