#include "flexmap/io/pickle_reader.h"

#include <cstring>
#include <memory>
#include <unordered_map>
#include <unordered_set>

#include "flexmap/core/error.h"

namespace flexmap::io {
namespace {

// A Python value as far as a torch.save state dict needs one.
struct PyObj;
using Obj = std::shared_ptr<PyObj>;
struct PyObj {
  enum class Kind {
    kNone,
    kBool,
    kInt,
    kFloat,
    kStr,
    kBytes,
    kTuple,
    kList,
    kDict,
    kGlobal,
    kStorage,
    kTensor,
    kOther
  };
  Kind kind = Kind::kNone;
  int64_t i = 0;
  double f = 0.0;
  std::string s;                             // str, bytes, global "module.name"
  std::vector<Obj> items;                    // tuple, list
  std::vector<std::pair<Obj, Obj>> entries;  // dict
  StorageRef storage;
  TensorRef tensor;
};

Obj make(PyObj::Kind kind) {
  auto o = std::make_shared<PyObj>();
  o->kind = kind;
  return o;
}

torch::Dtype storage_dtype(const std::string& global, const std::string& context) {
  static const std::unordered_map<std::string, torch::Dtype> kTypes = {
      {"torch.FloatStorage", torch::kFloat32}, {"torch.DoubleStorage", torch::kFloat64},
      {"torch.HalfStorage", torch::kFloat16},  {"torch.BFloat16Storage", torch::kBFloat16},
      {"torch.LongStorage", torch::kInt64},    {"torch.IntStorage", torch::kInt32},
      {"torch.ShortStorage", torch::kInt16},   {"torch.CharStorage", torch::kInt8},
      {"torch.ByteStorage", torch::kUInt8},    {"torch.BoolStorage", torch::kBool}};
  const auto it = kTypes.find(global);
  if (it == kTypes.end()) throw input_error(context, "unsupported storage type '" + global + "'");
  return it->second;
}

// The globals a state dict's pickle may name: the tensor rebuild functions, OrderedDict and the
// storage types. Any other (os.system, builtins.eval, a class of the saving program) is refused
// with its name, before anything could use it (this reader never runs code, but refusing keeps
// it to state dicts and says why another file is not one).
bool allowed_global(const std::string& name) {
  static const std::unordered_set<std::string> kAllowed = {"collections.OrderedDict",
                                                           "torch._utils._rebuild_tensor_v2",
                                                           "torch._utils._rebuild_tensor",
                                                           "torch._utils._rebuild_parameter",
                                                           "torch._utils._rebuild_parameter_with_state",
                                                           "torch.FloatStorage",
                                                           "torch.DoubleStorage",
                                                           "torch.HalfStorage",
                                                           "torch.BFloat16Storage",
                                                           "torch.LongStorage",
                                                           "torch.IntStorage",
                                                           "torch.ShortStorage",
                                                           "torch.CharStorage",
                                                           "torch.ByteStorage",
                                                           "torch.BoolStorage"};
  // Other tensor rebuilders are refused later with their own message ("unsupported tensor kind").
  return kAllowed.count(name) > 0 || name.rfind("torch._utils._rebuild", 0) == 0;
}

// The unpickler: the protocol-2..4 opcodes that torch.save emits for a state dict.
class Unpickler {
 public:
  Unpickler(const char* data, size_t size, std::string context)
      : p_(data), end_(data + size), ctx_(std::move(context)) {}

  Obj run() {
    while (true) {
      const uint8_t op = u8();
      switch (op) {
        case 0x80:
          u8();
          break;  // PROTO
        case 0x95:
          take(8);
          break;  // FRAME
        case '.':
          return pop();  // STOP
        case '(':
          marks_.push_back(stack_.size());
          break;
        case '}':
          push(make(PyObj::Kind::kDict));
          break;
        case ']':
          push(make(PyObj::Kind::kList));
          break;
        case ')':
          push(make(PyObj::Kind::kTuple));
          break;
        case 't': {
          auto t = make(PyObj::Kind::kTuple);
          t->items = pop_mark();
          push(t);
          break;
        }
        case 0x85:
        case 0x86:
        case 0x87: {  // TUPLE1..3
          auto t = make(PyObj::Kind::kTuple);
          const size_t n = op - 0x84;
          need(n);
          t->items.assign(stack_.end() - n, stack_.end());
          stack_.resize(stack_.size() - n);
          push(t);
          break;
        }
        case 'N':
          push(make(PyObj::Kind::kNone));
          break;
        case 0x88:
        case 0x89: {
          auto b = make(PyObj::Kind::kBool);
          b->i = op == 0x88;
          push(b);
          break;
        }
        case 'J': {
          int32_t v;
          std::memcpy(&v, take(4), 4);
          push_int(v);
          break;
        }
        case 'K':
          push_int(u8());
          break;
        case 'M': {
          uint16_t v;
          std::memcpy(&v, take(2), 2);
          push_int(v);
          break;
        }
        case 0x8a: {  // LONG1
          const size_t n = u8();
          if (n > 8) fail("integer wider than 64 bits");
          const auto* b = reinterpret_cast<const uint8_t*>(take(n));
          uint64_t v = 0;
          for (size_t k = 0; k < n; ++k) v |= static_cast<uint64_t>(b[k]) << (8 * k);
          if (n > 0 && n < 8 && (b[n - 1] & 0x80)) v |= ~uint64_t{0} << (8 * n);
          push_int(static_cast<int64_t>(v));
          break;
        }
        case 'G': {  // BINFLOAT (big-endian)
          const auto* b = reinterpret_cast<const uint8_t*>(take(8));
          uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | b[k];
          auto f = make(PyObj::Kind::kFloat);
          std::memcpy(&f->f, &bits, 8);
          push(f);
          break;
        }
        case 'X':
          push_str(PyObj::Kind::kStr, u32());
          break;  // BINUNICODE
        case 0x8c:
          push_str(PyObj::Kind::kStr, u8());
          break;  // SHORT_BINUNICODE
        case 0x8d:
          push_str(PyObj::Kind::kStr, u64());
          break;  // BINUNICODE8
        case 'T':
        case 'B':
          push_str(PyObj::Kind::kBytes, u32());
          break;  // BINSTRING, BINBYTES
        case 'U':
        case 'C':
          push_str(PyObj::Kind::kBytes, u8());
          break;     // SHORT_BINSTRING/BYTES
        case 'c': {  // GLOBAL
          auto g = make(PyObj::Kind::kGlobal);
          const std::string module = line();
          g->s = module + "." + line();
          check_global(g->s);
          push(g);
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          const Obj name = pop(), module = pop();
          auto g = make(PyObj::Kind::kGlobal);
          g->s = module->s + "." + name->s;
          check_global(g->s);
          push(g);
          break;
        }
        case 'q':
          memo_[u8()] = top();
          break;  // BINPUT
        case 'r':
          memo_[u32()] = top();
          break;  // LONG_BINPUT
        case 0x94:
          memo_[static_cast<uint32_t>(memo_.size())] = top();
          break;  // MEMOIZE
        case 'h':
          push(get(u8()));
          break;  // BINGET
        case 'j':
          push(get(u32()));
          break;  // LONG_BINGET
        case '0':
          pop();
          break;  // POP
        case '1':
          pop_mark();
          break;  // POP_MARK
        case '2':
          push(top());
          break;  // DUP
        case 'Q':
          push(persistent(pop()));
          break;  // BINPERSID
        case 'R': {
          const Obj args = pop(), fn = pop();
          push(reduce(fn, args));
          break;
        }
        case 0x81: {
          pop();
          pop();
          push(make(PyObj::Kind::kOther));
          break;
        }  // NEWOBJ
        case 'b':
          pop();
          break;  // BUILD: OrderedDict._metadata etc., not needed
        case 's': {
          const Obj v = pop(), k = pop();
          dict_top()->entries.emplace_back(k, v);
          break;
        }
        case 'u': {
          auto kv = pop_mark();
          if (kv.size() % 2) fail("SETITEMS with an odd number of items");
          const Obj d = dict_top();
          for (size_t k = 0; k < kv.size(); k += 2) d->entries.emplace_back(kv[k], kv[k + 1]);
          break;
        }
        case 'a': {
          const Obj v = pop();
          list_top()->items.push_back(v);
          break;
        }
        case 'e': {
          auto vs = pop_mark();
          auto l = list_top();
          l->items.insert(l->items.end(), vs.begin(), vs.end());
          break;
        }
        default:
          fail("unsupported pickle opcode 0x" + hex(op));
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw input_error(ctx_, "data.pkl: " + what + " (at byte " + std::to_string(pos_) + ")");
  }
  static std::string hex(uint8_t v) {
    const char* d = "0123456789abcdef";
    return {d[v >> 4], d[v & 15]};
  }
  const char* take(size_t n) {
    if (static_cast<size_t>(end_ - p_) < n) fail("truncated pickle");
    const char* at = p_;
    p_ += n;
    pos_ += n;
    return at;
  }
  uint8_t u8() { return static_cast<uint8_t>(*take(1)); }
  uint32_t u32() {
    uint32_t v;
    std::memcpy(&v, take(4), 4);
    return v;
  }
  uint64_t u64() {
    uint64_t v;
    std::memcpy(&v, take(8), 8);
    return v;
  }
  std::string line() {
    const char* nl = static_cast<const char*>(std::memchr(p_, '\n', end_ - p_));
    if (!nl) fail("truncated GLOBAL");
    std::string s(p_, nl);
    take(nl - p_ + 1);
    return s;
  }
  void push(Obj o) { stack_.push_back(std::move(o)); }
  void push_int(int64_t v) {
    auto o = make(PyObj::Kind::kInt);
    o->i = v;
    push(o);
  }
  void push_str(PyObj::Kind kind, uint64_t n) {
    auto o = make(kind);
    o->s.assign(take(n), n);
    push(o);
  }
  void need(size_t n) const {
    const size_t floor = marks_.empty() ? 0 : marks_.back();
    if (stack_.size() < floor + n) fail("stack underflow");
  }
  Obj top() const {
    need(1);
    return stack_.back();
  }
  Obj pop() {
    need(1);
    Obj o = stack_.back();
    stack_.pop_back();
    return o;
  }
  std::vector<Obj> pop_mark() {
    if (marks_.empty()) fail("no MARK on the stack");
    const size_t m = marks_.back();
    marks_.pop_back();
    std::vector<Obj> items(stack_.begin() + m, stack_.end());
    stack_.resize(m);
    return items;
  }
  Obj get(uint32_t id) const {
    const auto it = memo_.find(id);
    if (it == memo_.end()) fail("memo key " + std::to_string(id) + " not found");
    return it->second;
  }
  Obj dict_top() const {
    Obj d = top();
    if (d->kind != PyObj::Kind::kDict) fail("SETITEM(S) on a non-dict");
    return d;
  }
  Obj list_top() const {
    Obj l = top();
    if (l->kind != PyObj::Kind::kList) fail("APPEND(S) on a non-list");
    return l;
  }

  Obj persistent(const Obj& pid) const {
    // ('storage', <storage type>, key, location, numel)
    if (pid->kind != PyObj::Kind::kTuple || pid->items.size() < 5 || pid->items[0]->s != "storage" ||
        pid->items[1]->kind != PyObj::Kind::kGlobal || pid->items[4]->kind != PyObj::Kind::kInt) {
      fail("unsupported persistent id (not a torch.save storage)");
    }
    auto o = make(PyObj::Kind::kStorage);
    o->storage.dtype = storage_dtype(pid->items[1]->s, ctx_);
    o->storage.key = pid->items[2]->s;
    o->storage.numel = pid->items[4]->i;
    return o;
  }

  std::vector<int64_t> ints(const Obj& t) const {
    if (t->kind != PyObj::Kind::kTuple) fail("tensor size/stride is not a tuple");
    std::vector<int64_t> v;
    for (const auto& x : t->items) {
      if (x->kind != PyObj::Kind::kInt) fail("tensor size/stride holds a non-integer");
      v.push_back(x->i);
    }
    return v;
  }

  void check_global(const std::string& name) const {
    if (!allowed_global(name)) {
      fail("refused: the pickle names the global '" + name +
           "', which a state dict does not (only tensor rebuilders, OrderedDict and storage types are accepted)");
    }
  }

  Obj reduce(const Obj& fn, const Obj& args) const {
    if (fn->kind != PyObj::Kind::kGlobal || args->kind != PyObj::Kind::kTuple) return make(PyObj::Kind::kOther);
    const auto& a = args->items;
    if (fn->s == "collections.OrderedDict") return make(PyObj::Kind::kDict);
    if (fn->s == "torch._utils._rebuild_tensor_v2" || fn->s == "torch._utils._rebuild_tensor") {
      if (a.size() < 4 || a[0]->kind != PyObj::Kind::kStorage || a[1]->kind != PyObj::Kind::kInt) {
        fail("malformed _rebuild_tensor_v2 arguments");
      }
      auto t = make(PyObj::Kind::kTensor);
      t->tensor.storage = a[0]->storage;
      t->tensor.offset = a[1]->i;
      t->tensor.sizes = ints(a[2]);
      t->tensor.strides = ints(a[3]);
      if (t->tensor.sizes.size() != t->tensor.strides.size()) fail("tensor size and stride differ in rank");
      return t;
    }
    if (fn->s == "torch._utils._rebuild_parameter" || fn->s == "torch._utils._rebuild_parameter_with_state") {
      if (a.empty() || a[0]->kind != PyObj::Kind::kTensor) fail("malformed _rebuild_parameter arguments");
      return a[0];
    }
    if (fn->s.rfind("torch._utils._rebuild", 0) == 0) fail("unsupported tensor kind '" + fn->s + "'");
    return make(PyObj::Kind::kOther);
  }

  const char* p_;
  const char* end_;
  size_t pos_ = 0;
  std::string ctx_;
  std::vector<Obj> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint32_t, Obj> memo_;
};

}  // namespace

std::vector<std::pair<std::string, TensorRef>> parse_state_dict_pickle(const char* data, size_t size,
                                                                       const std::string& context) {
  const Obj root = Unpickler(data, size, context).run();
  if (root->kind != PyObj::Kind::kDict) throw input_error(context, "data.pkl does not hold a dict: not a state dict");
  std::vector<std::pair<std::string, TensorRef>> out;
  for (const auto& [k, v] : root->entries) {
    if (k->kind == PyObj::Kind::kStr && v->kind == PyObj::Kind::kTensor) out.emplace_back(k->s, v->tensor);
  }
  return out;
}

}  // namespace flexmap::io
