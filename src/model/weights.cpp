#include "model/weights.h"

#include <caffe2/serialize/inline_container.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <unordered_map>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "core/zip.h"

namespace toi::model {
namespace {

// ---- a pickle virtual machine for the subset PyTorch writes -----------------------------------
// Values of the pickle: only what torch.save of a state dict (or of a dict of tensors) contains.
struct Value;
using ValuePtr = std::shared_ptr<Value>;

// A storage named by a persistent id; its data arrive from the zip entry or, in the legacy
// format, after the pickles.
struct StorageRef {
  std::string key;
  at::ScalarType dtype = at::kFloat;
  int64_t numel = 0;
  torch::Tensor data;  // [numel] once loaded
};

struct Value {
  enum Kind { kNone, kBool, kInt, kFloat, kString, kTuple, kList, kDict, kGlobal, kStorage, kTensor, kMark };
  Kind kind = kNone;
  int64_t i = 0;
  double f = 0;
  std::string s;                 // string, or "module.name" of a global
  std::vector<ValuePtr> items;   // tuple, list
  std::vector<std::pair<ValuePtr, ValuePtr>> dict;
  std::shared_ptr<StorageRef> storage;
  // A tensor: a view of a storage, materialised after every storage is read.
  int64_t offset = 0;
  std::vector<int64_t> size, stride;
};

ValuePtr make(Value::Kind kind) {
  auto v = std::make_shared<Value>();
  v->kind = kind;
  return v;
}

const std::unordered_map<std::string, at::ScalarType>& storage_types() {
  static const std::unordered_map<std::string, at::ScalarType> types{
      {"torch.FloatStorage", at::kFloat},   {"torch.DoubleStorage", at::kDouble}, {"torch.HalfStorage", at::kHalf},
      {"torch.BFloat16Storage", at::kBFloat16}, {"torch.LongStorage", at::kLong}, {"torch.IntStorage", at::kInt},
      {"torch.ShortStorage", at::kShort},   {"torch.CharStorage", at::kChar},     {"torch.ByteStorage", at::kByte},
      {"torch.BoolStorage", at::kBool}};
  return types;
}

class Unpickler {
 public:
  Unpickler(const std::string& origin, const char* data, size_t size, size_t pos = 0)
      : origin_(origin), data_(data), size_(size), pos_(pos) {}

  // Runs one pickle to its STOP; returns the value.
  ValuePtr run() {
    stack_.clear();
    marks_.clear();
    memo_.clear();
    while (true) {
      const uint8_t op = byte();
      switch (op) {
        case 0x80: byte(); break;  // PROTO
        case 0x95: bytes(8); break;  // FRAME (protocol 4)
        case '.': {                // STOP
          ValuePtr v = pop();
          return v;
        }
        case 'c': {  // GLOBAL module\nname\n
          auto g = make(Value::kGlobal);
          std::string module = line(), name = line();
          g->s = module + "." + name;
          push(g);
          break;
        }
        case ')': push(make(Value::kTuple)); break;
        case ']': push(make(Value::kList)); break;
        case '}': push(make(Value::kDict)); break;
        case '(': marks_.push_back(stack_.size()); break;
        case 'N': push(make(Value::kNone)); break;
        case 0x88: case 0x89: {
          auto v = make(Value::kBool);
          v->i = op == 0x88;
          push(v);
          break;
        }
        case 'K': push_int(byte()); break;
        case 'M': push_int(le(2)); break;
        case 'J': push_int(static_cast<int32_t>(le(4))); break;
        case 0x8a: {  // LONG1: little-endian two's complement
          const int n = byte();
          if (n > 8) {  // only the legacy magic number is this long: keep it as text of its bytes
            auto v = make(Value::kString);
            v->s = bytes(n);
            push(v);
            break;
          }
          uint64_t u = n ? le(n) : 0;
          if (n && n < 8 && (u >> (8 * n - 1)) & 1) u |= ~uint64_t{0} << (8 * n);
          push_int(static_cast<int64_t>(u));
          break;
        }
        case 'G': {  // BINFLOAT: big-endian double
          std::string b = bytes(8);
          uint64_t u = 0;
          for (char c : b) u = (u << 8) | static_cast<uint8_t>(c);
          auto v = make(Value::kFloat);
          std::memcpy(&v->f, &u, 8);
          push(v);
          break;
        }
        case 'X': push_string(bytes(le(4))); break;    // BINUNICODE
        case 0x8c: push_string(bytes(byte())); break;  // SHORT_BINUNICODE
        case 'T': push_string(bytes(le(4))); break;    // BINSTRING
        case 'U': push_string(bytes(byte())); break;   // SHORT_BINSTRING
        case 'q': memo_[byte()] = top(); break;        // BINPUT
        case 'r': memo_[le(4)] = top(); break;         // LONG_BINPUT
        case 0x94: memo_[memo_.size()] = top(); break;  // MEMOIZE
        case 'h': push(get(byte())); break;             // BINGET
        case 'j': push(get(le(4))); break;              // LONG_BINGET
        case 't': {
          auto v = make(Value::kTuple);
          v->items = pop_to_mark();
          push(v);
          break;
        }
        case 0x85: case 0x86: case 0x87: {  // TUPLE1..3
          auto v = make(Value::kTuple);
          v->items.resize(op - 0x84);
          for (size_t k = v->items.size(); k-- > 0;) v->items[k] = pop();
          push(v);
          break;
        }
        case 'a': {  // APPEND
          ValuePtr item = pop();
          top()->items.push_back(item);
          break;
        }
        case 'e': {  // APPENDS
          auto items = pop_to_mark();
          for (auto& it : items) top()->items.push_back(it);
          break;
        }
        case 's': {  // SETITEM
          ValuePtr v = pop(), k = pop();
          dict_top()->dict.emplace_back(k, v);
          break;
        }
        case 'u': {  // SETITEMS
          auto items = pop_to_mark();
          if (items.size() % 2) fail("SETITEMS with an odd number of items");
          ValuePtr d = dict_top();
          for (size_t k = 0; k < items.size(); k += 2) d->dict.emplace_back(items[k], items[k + 1]);
          break;
        }
        case 'Q': push(persistent_load(pop())); break;  // BINPERSID
        case 'R': {                                      // REDUCE
          ValuePtr args = pop(), callable = pop();
          push(reduce(callable, args));
          break;
        }
        case 'b': pop(); break;  // BUILD: the state of an OrderedDict (its _metadata) is not needed
        default: fail("unsupported pickle opcode 0x" + hex(op));
      }
    }
  }

  size_t position() const { return pos_; }
  const std::vector<std::shared_ptr<StorageRef>>& storages() const { return storages_; }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(origin_, 0, "pickle at byte " + std::to_string(pos_) + ": " + what);
  }
  static std::string hex(uint8_t v) {
    const char* d = "0123456789abcdef";
    return std::string{d[v >> 4], d[v & 15]};
  }
  uint8_t byte() {
    if (pos_ >= size_) fail("unexpected end of data");
    return static_cast<uint8_t>(data_[pos_++]);
  }
  std::string bytes(size_t n) {
    if (n > size_ - pos_) fail("unexpected end of data");
    std::string out(data_ + pos_, n);
    pos_ += n;
    return out;
  }
  uint64_t le(int n) {
    uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= static_cast<uint64_t>(byte()) << (8 * k);
    return v;
  }
  std::string line() {
    std::string out;
    for (char c; (c = static_cast<char>(byte())) != '\n';) out += c;
    return out;
  }
  void push(ValuePtr v) { stack_.push_back(std::move(v)); }
  void push_int(int64_t i) {
    auto v = make(Value::kInt);
    v->i = i;
    push(v);
  }
  void push_string(std::string s) {
    auto v = make(Value::kString);
    v->s = std::move(s);
    push(v);
  }
  ValuePtr pop() {
    if (stack_.empty()) fail("stack underflow");
    ValuePtr v = stack_.back();
    stack_.pop_back();
    return v;
  }
  ValuePtr top() {
    if (stack_.empty()) fail("stack underflow");
    return stack_.back();
  }
  ValuePtr dict_top() {
    ValuePtr d = top();
    if (d->kind != Value::kDict) fail("SETITEM(S) on a non-dict");
    return d;
  }
  ValuePtr get(uint64_t key) {
    auto it = memo_.find(key);
    if (it == memo_.end()) fail("memo key " + std::to_string(key) + " not set");
    return it->second;
  }
  std::vector<ValuePtr> pop_to_mark() {
    if (marks_.empty()) fail("no MARK");
    const size_t m = marks_.back();
    marks_.pop_back();
    std::vector<ValuePtr> items(stack_.begin() + m, stack_.end());
    stack_.resize(m);
    return items;
  }
  int64_t as_int(const ValuePtr& v, const char* what) const {
    if (v->kind != Value::kInt) fail(std::string("expected an int for ") + what);
    return v->i;
  }
  std::vector<int64_t> as_ints(const ValuePtr& v, const char* what) const {
    if (v->kind != Value::kTuple && v->kind != Value::kList) fail(std::string("expected a tuple for ") + what);
    std::vector<int64_t> out;
    for (auto& it : v->items) out.push_back(as_int(it, what));
    return out;
  }

  // ('storage', torch.XStorage, key, location, numel[, view_metadata]) -> the storage.
  ValuePtr persistent_load(const ValuePtr& pid) {
    if (pid->kind != Value::kTuple || pid->items.size() < 5 || pid->items[0]->s != "storage")
      fail("persistent id is not a ('storage', type, key, location, size) tuple");
    const ValuePtr& type = pid->items[1];
    auto it = storage_types().find(type->s);
    if (type->kind != Value::kGlobal || it == storage_types().end()) fail("unknown storage type '" + type->s + "'");
    if (pid->items.size() > 5 && pid->items[5]->kind != Value::kNone) fail("storage views (legacy view_metadata) are not supported");
    const std::string key = pid->items[2]->s;
    auto found = storage_by_key_.find(key);
    if (found == storage_by_key_.end()) {
      auto ref = std::make_shared<StorageRef>();
      ref->key = key;
      ref->dtype = it->second;
      ref->numel = as_int(pid->items[4], "storage size");
      storages_.push_back(ref);
      found = storage_by_key_.emplace(key, ref).first;
    }
    auto v = make(Value::kStorage);
    v->storage = found->second;
    return v;
  }

  ValuePtr reduce(const ValuePtr& callable, const ValuePtr& args) {
    if (callable->kind != Value::kGlobal || args->kind != Value::kTuple) fail("REDUCE of a non-global");
    const std::string& name = callable->s;
    if (name == "collections.OrderedDict") return make(Value::kDict);
    if (name == "torch._utils._rebuild_tensor_v2" || name == "torch._utils._rebuild_tensor") {
      if (args->items.size() < 4 || args->items[0]->kind != Value::kStorage) fail(name + ": bad arguments");
      auto v = make(Value::kTensor);
      v->storage = args->items[0]->storage;
      v->offset = as_int(args->items[1], "storage offset");
      v->size = as_ints(args->items[2], "tensor size");
      v->stride = as_ints(args->items[3], "tensor stride");
      return v;
    }
    if (name == "torch._utils._rebuild_parameter") {
      if (args->items.empty() || args->items[0]->kind != Value::kTensor) fail(name + ": bad arguments");
      return args->items[0];
    }
    if (name == "torch.jit._pickle.restore_type_tag") {
      if (args->items.empty()) fail(name + ": bad arguments");
      return args->items[0];
    }
    fail("unsupported global '" + name + "'");
  }

  std::string origin_;
  const char* data_;
  size_t size_, pos_;
  std::vector<ValuePtr> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, ValuePtr> memo_;
  std::vector<std::shared_ptr<StorageRef>> storages_;
  std::unordered_map<std::string, std::shared_ptr<StorageRef>> storage_by_key_;
};

torch::Tensor storage_from_bytes(const StorageRef& ref, const char* data, size_t size, const std::string& origin) {
  const size_t need = static_cast<size_t>(ref.numel) * c10::elementSize(ref.dtype);
  if (size < need)
    throw Error(origin, 0, "storage '" + ref.key + "' holds " + std::to_string(size) + " bytes, expected " + std::to_string(need));
  torch::Tensor t = torch::empty({ref.numel}, torch::TensorOptions().dtype(ref.dtype));
  if (need) std::memcpy(t.data_ptr(), data, need);
  return t;
}

// The state dict of an unpickled top-level value (a dict of name -> tensor).
StateDict to_state_dict(const ValuePtr& root, const std::string& origin) {
  if (root->kind != Value::kDict) throw Error(origin, 0, "expected a dict of tensors at the top of the pickle");
  StateDict out;
  for (const auto& [k, v] : root->dict) {
    if (k->kind != Value::kString) throw Error(origin, 0, "state dict key is not a string");
    if (v->kind != Value::kTensor) throw Error(origin, 0, "state dict entry '" + k->s + "' is not a tensor");
    if (!v->storage->data.defined()) throw Error(origin, 0, "storage '" + v->storage->key + "' has no data");
    int64_t extent = v->offset;
    for (size_t d = 0; d < v->size.size(); ++d) extent += (v->size[d] - 1) * v->stride[d];
    if (!v->size.empty() && std::find(v->size.begin(), v->size.end(), 0) == v->size.end() && extent >= v->storage->numel)
      throw Error(origin, 0, "tensor '" + k->s + "' reaches beyond its storage");
    out[k->s] = v->storage->data.as_strided(v->size, v->stride, v->offset).clone();
  }
  return out;
}

StateDict read_zip_state_dict(caffe2::serialize::PyTorchStreamReader& reader, const std::string& origin) {
  if (!reader.hasRecord("data.pkl")) throw Error(origin, 0, "zip without data.pkl: not a torch.save file");
  auto [pkl, pkl_size] = reader.getRecord("data.pkl");
  Unpickler unpickler(origin, static_cast<const char*>(pkl.get()), pkl_size);
  ValuePtr root = unpickler.run();
  for (const auto& ref : unpickler.storages()) {
    const std::string record = "data/" + ref->key;
    if (!reader.hasRecord(record)) throw Error(origin, 0, "missing storage entry " + record);
    auto [data, size] = reader.getRecord(record);
    ref->data = storage_from_bytes(*ref, static_cast<const char*>(data.get()), size, origin);
  }
  return to_state_dict(root, origin);
}

// Legacy (pre-1.6): magic, protocol, sys_info, the object, the storage keys, then each storage
// as an int64 element count followed by its bytes.
StateDict read_legacy_state_dict(const std::string& bytes, const std::string& origin) {
  static const std::string kMagic = std::string("\x6c\xfc\x9c\x46\xf9\x20\x6a\xa8\x50\x19", 10);
  Unpickler header(origin, bytes.data(), bytes.size());
  ValuePtr magic = header.run();
  if (magic->kind != Value::kString || magic->s != kMagic) throw Error(origin, 0, "not a torch.save file (bad magic number)");
  Unpickler proto(origin, bytes.data(), bytes.size(), header.position());
  ValuePtr version = proto.run();
  if (version->kind != Value::kInt || version->i != 1001)
    throw Error(origin, 0, "legacy protocol version " + std::to_string(version->i) + " (expected 1001)");
  Unpickler sys_info(origin, bytes.data(), bytes.size(), proto.position());
  sys_info.run();
  Unpickler body(origin, bytes.data(), bytes.size(), sys_info.position());
  ValuePtr root = body.run();
  Unpickler keys(origin, bytes.data(), bytes.size(), body.position());
  ValuePtr key_list = keys.run();
  std::unordered_map<std::string, std::shared_ptr<StorageRef>> by_key;
  for (const auto& ref : body.storages()) by_key[ref->key] = ref;
  size_t pos = keys.position();
  for (const auto& key : key_list->items) {
    auto it = by_key.find(key->s);
    if (it == by_key.end()) throw Error(origin, 0, "legacy storage '" + key->s + "' is not used by the object");
    if (bytes.size() - pos < 8) throw Error(origin, 0, "truncated legacy storage '" + key->s + "'");
    int64_t numel = 0;
    std::memcpy(&numel, bytes.data() + pos, 8);
    pos += 8;
    if (numel != it->second->numel)
      throw Error(origin, 0, "legacy storage '" + key->s + "' has " + std::to_string(numel) + " elements, expected " +
                                 std::to_string(it->second->numel));
    it->second->data = storage_from_bytes(*it->second, bytes.data() + pos, bytes.size() - pos, origin);
    pos += static_cast<size_t>(numel) * c10::elementSize(it->second->dtype);
  }
  return to_state_dict(root, origin);
}

StateDict read_state_dict_bytes(const std::string& bytes, const std::string& origin) {
  if (!looks_like_zip(bytes)) return read_legacy_state_dict(bytes, origin);
  read_zip_index(bytes, origin);  // structure + CRC-32 of every entry: PyTorch's reader skips them
  try {
    std::istringstream in(bytes);
    caffe2::serialize::PyTorchStreamReader reader(&in);
    return read_zip_state_dict(reader, origin);
  } catch (const c10::Error& e) {
    throw Error(origin, 0, std::string("bad zip archive: ") + e.what_without_backtrace());
  }
}

std::string pickle_state_dict(const StateDict& state) {
  c10::Dict<std::string, at::Tensor> dict;
  for (const auto& [k, v] : state) dict.insert(k, v.detach().contiguous());
  std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
  return std::string(bytes.begin(), bytes.end());
}

std::string shape_text(const torch::Tensor& t) {
  std::string out = "[";
  for (int64_t d = 0; d < t.dim(); ++d) out += (d ? ", " : "") + std::to_string(t.size(d));
  return out + "]";
}

StateDict module_state(const torch::nn::Module& module) {
  StateDict out;
  for (const auto& p : module.named_parameters(true)) out[p.key()] = p.value();
  for (const auto& b : module.named_buffers(true)) out[b.key()] = b.value();
  return out;
}

CheckpointContents contents_of(const CheckpointHeader& header) {
  return {header.version, header.config_yaml, header.training_state};
}

}  // namespace

StateDict read_state_dict_file(const std::string& path) { return read_state_dict_bytes(read_file(path), path); }

void write_state_dict_file(const std::string& path, const StateDict& state) { atomic_write(path, pickle_state_dict(state)); }

void load_state_dict(torch::nn::Module& module, const StateDict& state, const std::string& origin,
                     const std::vector<std::string>& ignored_prefixes) {
  StateDict expected = module_state(module);
  auto ignored = [&](const std::string& key) {
    for (const auto& p : ignored_prefixes)
      if (key.compare(0, p.size(), p) == 0) return true;
    return false;
  };
  std::vector<std::string> missing, unexpected, misshaped;
  for (const auto& [k, v] : expected) {
    auto it = state.find(k);
    if (it == state.end()) missing.push_back(k + " " + shape_text(v));
    else if (it->second.sizes() != v.sizes())
      misshaped.push_back(k + ": file " + shape_text(it->second) + " vs model " + shape_text(v));
  }
  for (const auto& [k, v] : state)
    if (!expected.count(k) && !ignored(k)) unexpected.push_back(k + " " + shape_text(v));
  if (!missing.empty() || !unexpected.empty() || !misshaped.empty()) {
    std::string what = "state dict does not match the model";
    auto list = [&](const char* title, const std::vector<std::string>& keys) {
      if (keys.empty()) return;
      what += std::string("; ") + title + " (" + std::to_string(keys.size()) + "):";
      for (const auto& k : keys) what += " " + k + ",";
      what.pop_back();
    };
    list("missing keys", missing);
    list("unexpected keys", unexpected);
    list("wrong shapes", misshaped);
    throw Error(origin, 0, what);
  }
  torch::NoGradGuard no_grad;
  for (auto& [k, v] : expected) v.copy_(state.at(k));
}

void load_torchvision_resnet18(const std::string& path, torch::nn::Module& backbone) {
  load_state_dict(backbone, read_state_dict_file(path), path, {"fc."});
}

void save_checkpoint(const std::string& path, const torch::nn::Module& model, const std::string& config_yaml,
                     const std::string& training_state) {
  std::string out;
  {
    caffe2::serialize::PyTorchStreamWriter writer([&](const void* data, size_t size) {
      out.append(static_cast<const char*>(data), size);
      return size;
    });
    const std::string version = std::to_string(kCheckpointVersion);
    const std::string model_bytes = pickle_state_dict(module_state(model));
    writer.writeRecord(kCheckpointVersionRecord, version.data(), version.size());
    writer.writeRecord(kCheckpointConfigRecord, config_yaml.data(), config_yaml.size());
    writer.writeRecord(kCheckpointTrainingRecord, training_state.data(), training_state.size());
    writer.writeRecord(kCheckpointModelRecord, model_bytes.data(), model_bytes.size());
    writer.writeEndOfFile();
  }
  atomic_write(path, out);
}

CheckpointContents read_checkpoint_contents(const std::string& path) {
  const std::string bytes = read_file(path);
  return contents_of(read_checkpoint_header(bytes, path));  // the model bytes are never copied
}

CheckpointContents load_checkpoint(const std::string& path, torch::nn::Module& model) {
  const std::string bytes = read_file(path);
  const CheckpointHeader header = read_checkpoint_header(bytes, path);  // views into `bytes`
  load_state_dict(model, read_state_dict_bytes(std::string(header.model_bytes), path + ":model.pth"), path);
  return contents_of(header);
}

}  // namespace toi::model
