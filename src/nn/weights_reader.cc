#include "src/nn/weights_reader.h"

#include <zip.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>

#include "src/core/checksum.h"
#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/validate.h"

namespace glamr::nn {

int64_t NamedTensor::numel() const {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  return n;
}

std::string NamedTensor::ShapeString() const {
  std::ostringstream os;
  os << "[";
  for (size_t i = 0; i < shape.size(); ++i) os << (i ? ", " : "") << shape[i];
  os << "]";
  return os.str();
}

namespace {

constexpr size_t kMaxEntryBytes = size_t{1} << 31;  // no weights file comes near this

// ---------------------------------------------------------------------------------------------
// Zip archive (stored or deflated entries; libzip checks sizes and CRCs).

class Zip {
 public:
  Zip(const void* data, size_t size, const std::string& path) : path_(path) {
    zip_error_t err;
    zip_error_init(&err);
    zip_source_t* src = zip_source_buffer_create(data, size, 0, &err);
    if (!src) Fail("cannot open the buffer", &err);
    za_ = zip_open_from_source(src, ZIP_RDONLY | ZIP_CHECKCONS, &err);
    if (!za_) {
      zip_source_free(src);
      Fail("not a zip archive", &err);
    }
  }
  ~Zip() {
    if (za_) zip_discard(za_);
  }
  Zip(const Zip&) = delete;
  Zip& operator=(const Zip&) = delete;

  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    const zip_int64_t n = zip_get_num_entries(za_, 0);
    for (zip_int64_t i = 0; i < n; ++i) {
      const char* name = zip_get_name(za_, static_cast<zip_uint64_t>(i), 0);
      if (name) names.emplace_back(name);
    }
    return names;
  }

  bool Has(const std::string& name) const { return zip_name_locate(za_, name.c_str(), 0) >= 0; }

  // The entry's bytes; `expect` (when given) is the size it must have, checked before anything
  // is allocated.
  std::string Read(const std::string& name, size_t expect = std::string::npos, size_t max_bytes = kMaxEntryBytes) const {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat(za_, name.c_str(), 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE) || !(st.valid & ZIP_STAT_COMP_SIZE))
      throw MakeError(path_, ": damaged weights file (zip entry '", name, "' is missing)");
    // No entry may claim more than deflate can expand its stored bytes to (a damaged header
    // must not make us allocate gigabytes).
    if (st.size > max_bytes || st.size > st.comp_size * 1100 + 4096)
      throw MakeError(path_, ": damaged weights file (zip entry '", name, "' claims ", st.size, " bytes)");
    if (expect != std::string::npos && st.size != expect)
      throw MakeError(path_, ": damaged weights file (zip entry '", name, "' has ", st.size, " bytes, expected ", expect, ")");
    zip_file_t* f = zip_fopen(za_, name.c_str(), 0);
    if (!f) throw MakeError(path_, ": damaged weights file (cannot open zip entry '", name, "': ", zip_strerror(za_), ")");
    std::string out(static_cast<size_t>(st.size), '\0');
    const zip_int64_t got = out.empty() ? 0 : zip_fread(f, out.data(), out.size());
    std::string why = got < 0 ? zip_file_strerror(f) : "";
    // One more byte must not be there, and the entry's CRC is checked at its end.
    char extra;
    const zip_int64_t more = got == static_cast<zip_int64_t>(out.size()) ? zip_fread(f, &extra, 1) : 0;
    if (more < 0) why = zip_file_strerror(f);
    zip_fclose(f);
    if (got != static_cast<zip_int64_t>(out.size()) || more != 0)
      throw MakeError(path_, ": damaged weights file (zip entry '", name, "' is unreadable", why.empty() ? "" : ": ", why,
                      "): the file is corrupt; restore it (git checkout, a backup) or retrain");
    return out;
  }

 private:
  [[noreturn]] void Fail(const char* what, zip_error_t* err) {
    const std::string msg = zip_error_strerror(err);
    zip_error_fini(err);
    throw MakeError(path_, ": not a readable weights file (", what, ": ", msg, ")");
  }
  std::string path_;
  zip_t* za_ = nullptr;
};

// ---------------------------------------------------------------------------------------------
// Pickle: the opcodes torch's pickler writes for a module of strings and tensors.

struct Value;
using ValuePtr = std::shared_ptr<Value>;
struct Value {
  enum Kind { kMark, kNone, kBool, kInt, kString, kGlobal, kTuple, kDict, kStorage, kTensor, kObject, kFloat } kind;
  int64_t i = 0;
  double f = 0;
  std::string s, s2;            // string; global module/name; storage key/dtype
  std::vector<ValuePtr> items;  // tuple; dict as key, value, key, value, ...; object: [class, state]
  NamedTensor tensor;           // kTensor (name empty)
  int depth = 0;                // nesting of tuples (bounded, so that destruction cannot recurse deeply)
};

ValuePtr Make(Value::Kind k) {
  auto v = std::make_shared<Value>();
  v->kind = k;
  return v;
}

const char* KindName(Value::Kind k) {
  switch (k) {
    case Value::kMark: return "mark";
    case Value::kNone: return "None";
    case Value::kBool: return "bool";
    case Value::kInt: return "int";
    case Value::kString: return "string";
    case Value::kGlobal: return "global";
    case Value::kTuple: return "tuple";
    case Value::kDict: return "dict";
    case Value::kStorage: return "storage";
    case Value::kTensor: return "tensor";
    case Value::kObject: return "object";
    case Value::kFloat: return "float";
  }
  return "?";
}

class Unpickler {
 public:
  Unpickler(const std::string& bytes, const Zip& zip, const std::string& prefix, const std::string& path)
      : b_(bytes), zip_(zip), prefix_(prefix), path_(path) {}

  ValuePtr Run() {
    while (true) {
      const size_t at = pos_;
      const uint8_t op = U8();
      switch (op) {
        case 0x80:  // PROTO
          if (U8() > 5) Bad(at, "unsupported pickle protocol");
          break;
        case '.':  // STOP
          if (stack_.size() != 1 || stack_[0]->kind == Value::kMark) Bad(at, "stack not a single value at STOP");
          return stack_[0];
        case '(': Push(Make(Value::kMark)); break;
        case 'N': Push(Make(Value::kNone)); break;
        case 0x88:
        case 0x89: {
          auto v = Make(Value::kBool);
          v->i = op == 0x88;
          Push(v);
          break;
        }
        case 'K': PushInt(U8()); break;
        case 'M': PushInt(U16()); break;
        case 'J': PushInt(static_cast<int32_t>(U32())); break;
        case 0x8a: {  // LONG1: little-endian two's complement, up to 8 bytes here
          const uint8_t n = U8();
          if (n > 8) Bad(at, "integer too large");
          const std::string raw = Bytes(n);
          uint64_t u = 0;
          for (size_t k = 0; k < n; ++k) u |= static_cast<uint64_t>(static_cast<uint8_t>(raw[k])) << (8 * k);
          if (n > 0 && n < 8 && (static_cast<uint8_t>(raw[n - 1]) & 0x80)) u |= ~uint64_t{0} << (8 * n);
          PushInt(static_cast<int64_t>(u));
          break;
        }
        case 'G': {  // BINFLOAT, big-endian double
          const std::string raw = Bytes(8);
          uint64_t u = 0;
          for (int k = 0; k < 8; ++k) u = (u << 8) | static_cast<uint8_t>(raw[k]);
          auto v = Make(Value::kFloat);
          std::memcpy(&v->f, &u, 8);
          Push(v);
          break;
        }
        case 'X': {  // BINUNICODE
          auto v = Make(Value::kString);
          v->s = Bytes(U32());
          Push(v);
          break;
        }
        case 0x8c: {  // SHORT_BINUNICODE
          auto v = Make(Value::kString);
          v->s = Bytes(U8());
          Push(v);
          break;
        }
        case 'c': {  // GLOBAL module\nname\n
          auto v = Make(Value::kGlobal);
          v->s = Line(at);
          v->s2 = Line(at);
          Push(v);
          break;
        }
        case ')': Push(Make(Value::kTuple)); break;
        case 't': {
          auto v = Make(Value::kTuple);
          v->items = PopToMark(at);
          PushTuple(v, at);
          break;
        }
        case 0x85:
        case 0x86:
        case 0x87: {  // TUPLE1..3
          const size_t n = op - 0x84u;
          if (stack_.size() < n) Bad(at, "stack underflow");
          auto v = Make(Value::kTuple);
          v->items.assign(stack_.end() - static_cast<std::ptrdiff_t>(n), stack_.end());
          stack_.resize(stack_.size() - n);
          for (const auto& x : v->items)
            if (x->kind == Value::kMark) Bad(at, "mark inside a tuple");
          PushTuple(v, at);
          break;
        }
        case '}': Push(Make(Value::kDict)); break;
        case 's': {  // SETITEM
          ValuePtr val = Pop(at), key = Pop(at);
          ValuePtr d = Top(at);
          if (d->kind != Value::kDict) Bad(at, "SETITEM on a non-dict");
          CheckDictValue(key, at);
          CheckDictValue(val, at);
          d->items.push_back(key);
          d->items.push_back(val);
          break;
        }
        case 'u': {  // SETITEMS
          std::vector<ValuePtr> kv = PopToMark(at);
          if (kv.size() % 2) Bad(at, "odd number of items in SETITEMS");
          ValuePtr d = Top(at);
          if (d->kind != Value::kDict) Bad(at, "SETITEMS on a non-dict");
          for (const ValuePtr& x : kv) CheckDictValue(x, at);
          d->items.insert(d->items.end(), kv.begin(), kv.end());
          break;
        }
        case 'q': Memo(U8(), at); break;
        case 'r': Memo(U32(), at); break;
        case 'h': Push(Get(U8(), at)); break;
        case 'j': Push(Get(U32(), at)); break;
        case 'Q': Push(PersistentLoad(Pop(at), at)); break;  // BINPERSID
        case 'R': {                                         // REDUCE
          ValuePtr args = Pop(at), fn = Pop(at);
          Push(Reduce(fn, args, at));
          break;
        }
        case 0x81: {  // NEWOBJ
          ValuePtr args = Pop(at), cls = Pop(at);
          if (cls->kind != Value::kGlobal || cls->s.rfind("__torch__", 0) != 0 || args->kind != Value::kTuple ||
              !args->items.empty())
            Bad(at, "NEWOBJ of something other than a torch module");
          auto v = Make(Value::kObject);
          v->items = {cls, Make(Value::kNone)};
          Push(v);
          break;
        }
        case 'b': {  // BUILD
          ValuePtr state = Pop(at);
          ValuePtr obj = Top(at);
          if (obj->kind != Value::kObject || state->kind != Value::kDict) Bad(at, "BUILD of something other than a module");
          obj->items[1] = state;
          break;
        }
        default: {
          std::ostringstream os;
          os << "unsupported pickle opcode 0x" << std::hex << static_cast<int>(op);
          Bad(at, os.str());
        }
      }
    }
  }

 private:
  [[noreturn]] void Bad(size_t at, const std::string& what) const {
    throw MakeError(path_, ": damaged or unsupported weights file (", prefix_, "data.pkl at byte ", at, ": ", what, ")");
  }
  void Need(size_t n) const {
    if (n > b_.size() - pos_) Bad(pos_, "truncated");
  }
  uint8_t U8() {
    Need(1);
    return static_cast<uint8_t>(b_[pos_++]);
  }
  uint32_t U16() {
    Need(2);
    const uint32_t v = static_cast<uint8_t>(b_[pos_]) | static_cast<uint32_t>(static_cast<uint8_t>(b_[pos_ + 1])) << 8;
    pos_ += 2;
    return v;
  }
  uint32_t U32() {
    Need(4);
    uint32_t v = 0;
    for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(b_[pos_ + k]);
    pos_ += 4;
    return v;
  }
  std::string Bytes(size_t n) {
    Need(n);
    std::string s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::string Line(size_t at) {
    const size_t nl = b_.find('\n', pos_);
    if (nl == std::string::npos || nl - pos_ > 256) Bad(at, "bad GLOBAL");
    std::string s = b_.substr(pos_, nl - pos_);
    pos_ = nl + 1;
    return s;
  }
  void Push(ValuePtr v) {
    if (stack_.size() > 100000) Bad(pos_, "stack too deep");
    stack_.push_back(std::move(v));
  }
  void PushTuple(const ValuePtr& v, size_t at) {
    for (const auto& x : v->items) v->depth = std::max(v->depth, x->depth + 1);
    if (v->depth > 32) Bad(at, "tuples nested too deeply");
    Push(v);
  }
  // What a dict may hold: the module state's strings and tensors, and numbers; no containers,
  // so that no value can end up inside itself.
  void CheckDictValue(const ValuePtr& v, size_t at) const {
    if (v->kind == Value::kDict || v->kind == Value::kObject || v->kind == Value::kTuple || v->kind == Value::kGlobal ||
        v->kind == Value::kStorage)
      Bad(at, std::string("a dict holds a ") + KindName(v->kind));
  }
  void PushInt(int64_t i) {
    auto v = Make(Value::kInt);
    v->i = i;
    Push(v);
  }
  ValuePtr Pop(size_t at) {
    if (stack_.empty() || stack_.back()->kind == Value::kMark) Bad(at, "stack underflow");
    ValuePtr v = stack_.back();
    stack_.pop_back();
    return v;
  }
  ValuePtr Top(size_t at) {
    if (stack_.empty() || stack_.back()->kind == Value::kMark) Bad(at, "stack underflow");
    return stack_.back();
  }
  std::vector<ValuePtr> PopToMark(size_t at) {
    size_t k = stack_.size();
    while (k > 0 && stack_[k - 1]->kind != Value::kMark) --k;
    if (k == 0) Bad(at, "no mark");
    std::vector<ValuePtr> items(stack_.begin() + static_cast<std::ptrdiff_t>(k), stack_.end());
    stack_.resize(k - 1);
    return items;
  }
  void Memo(uint32_t idx, size_t at) {
    if (idx > 1000000) Bad(at, "memo index too large");
    memo_[idx] = Top(at);
  }
  ValuePtr Get(uint32_t idx, size_t at) {
    const auto it = memo_.find(idx);
    if (it == memo_.end()) Bad(at, "memo entry " + std::to_string(idx) + " is not set");
    return it->second;
  }

  static bool IsInt(const ValuePtr& v) { return v->kind == Value::kInt; }

  ValuePtr PersistentLoad(const ValuePtr& t, size_t at) {
    // ('storage', torch.FloatStorage, key, location, numel)
    if (t->kind != Value::kTuple || t->items.size() != 5 || t->items[0]->kind != Value::kString || t->items[0]->s != "storage" ||
        t->items[1]->kind != Value::kGlobal || t->items[2]->kind != Value::kString || t->items[3]->kind != Value::kString ||
        !IsInt(t->items[4]))
      Bad(at, "persistent id is not a storage");
    if (t->items[1]->s != "torch" || t->items[1]->s2 != "FloatStorage")
      Bad(at, "storage of type " + t->items[1]->s + "." + t->items[1]->s2 + " (only float32 tensors are supported)");
    auto v = Make(Value::kStorage);
    v->s = t->items[2]->s;
    v->i = t->items[4]->i;
    if (v->i < 0 || v->i > static_cast<int64_t>(kMaxEntryBytes / sizeof(float))) Bad(at, "storage size out of range");
    return v;
  }

  ValuePtr Reduce(const ValuePtr& fn, const ValuePtr& args, size_t at) {
    if (fn->kind != Value::kGlobal || args->kind != Value::kTuple) Bad(at, "REDUCE of something other than a known global");
    if (fn->s == "collections" && fn->s2 == "OrderedDict") {
      if (!args->items.empty()) Bad(at, "OrderedDict with arguments");
      return Make(Value::kDict);
    }
    if (fn->s == "torch._utils" && fn->s2 == "_rebuild_tensor_v2") return RebuildTensor(args->items, at);
    Bad(at, "call of " + fn->s + "." + fn->s2 + " is not supported");
  }

  ValuePtr RebuildTensor(const std::vector<ValuePtr>& a, size_t at) {
    // (storage, offset, size, stride, requires_grad, backward_hooks)
    if (a.size() < 4 || a[0]->kind != Value::kStorage || !IsInt(a[1]) || a[2]->kind != Value::kTuple || a[3]->kind != Value::kTuple ||
        a[2]->items.size() != a[3]->items.size())
      Bad(at, "malformed tensor");
    const ValuePtr& storage = a[0];
    const int64_t offset = a[1]->i;
    auto v = Make(Value::kTensor);
    std::vector<int64_t> stride;
    int64_t numel = 1, last = offset;  // last: the largest element index read
    for (size_t k = 0; k < a[2]->items.size(); ++k) {
      if (!IsInt(a[2]->items[k]) || !IsInt(a[3]->items[k])) Bad(at, "malformed tensor shape");
      const int64_t n = a[2]->items[k]->i, s = a[3]->items[k]->i;
      if (n < 0 || n > (int64_t{1} << 31) || s < 0 || s > (int64_t{1} << 31)) Bad(at, "tensor shape or stride out of range");
      v->tensor.shape.push_back(n);
      stride.push_back(s);
      numel *= n;
      if (numel > (int64_t{1} << 31)) Bad(at, "tensor too large");
      if (n > 0) last += (n - 1) * s;
    }
    if (offset < 0 || (numel > 0 && last >= storage->i) || numel > storage->i) Bad(at, "tensor lies outside its storage");
    const std::vector<float>& data = StorageData(*storage, at);
    v->tensor.data.resize(static_cast<size_t>(numel));
    bool contiguous = true;
    for (int64_t k = static_cast<int64_t>(stride.size()) - 1, expect = 1; k >= 0; --k) {
      if (v->tensor.shape[k] != 1 && stride[k] != expect) contiguous = false;
      expect *= v->tensor.shape[k];
    }
    if (contiguous) {  // the usual case: one copy (in bounds: offset + numel - 1 <= last)
      if (numel > 0) std::memcpy(v->tensor.data.data(), data.data() + offset, static_cast<size_t>(numel) * sizeof(float));
      return v;
    }
    // Copy in row-major order whatever the strides.
    std::vector<int64_t> idx(v->tensor.shape.size(), 0);
    for (int64_t e = 0; e < numel; ++e) {
      int64_t src = offset;
      for (size_t k = 0; k < idx.size(); ++k) src += idx[k] * stride[k];
      v->tensor.data[static_cast<size_t>(e)] = data[static_cast<size_t>(src)];
      for (size_t k = idx.size(); k-- > 0;) {
        if (++idx[k] < v->tensor.shape[k]) break;
        idx[k] = 0;
      }
    }
    return v;
  }

  const std::vector<float>& StorageData(const Value& storage, size_t at) {
    auto it = storages_.find(storage.s);
    if (it != storages_.end()) {
      if (static_cast<int64_t>(it->second.size()) != storage.i) Bad(at, "storage '" + storage.s + "' with two sizes");
      return it->second;
    }
    if (storage.s.empty() || storage.s.find_first_not_of("0123456789") != std::string::npos)
      Bad(at, "storage key '" + storage.s + "' is not a number");
    const std::string name = prefix_ + "data/" + storage.s;
    const std::string raw = zip_.Read(name, static_cast<size_t>(storage.i) * sizeof(float));
    std::vector<float> f(static_cast<size_t>(storage.i));
    if (!raw.empty()) std::memcpy(f.data(), raw.data(), raw.size());  // little-endian, as torch writes on x86/ARM
    return storages_.emplace(storage.s, std::move(f)).first->second;
  }

  const std::string& b_;
  const Zip& zip_;
  std::string prefix_, path_;
  size_t pos_ = 0;
  std::vector<ValuePtr> stack_;
  std::map<uint32_t, ValuePtr> memo_;
  std::map<std::string, std::vector<float>> storages_;
};

}  // namespace

WeightsFileContents ParseWeightsFile(const void* data, size_t size, const std::string& path) {
  const Zip zip(data, size, path);
  // The archive's folder: torch names it after the archive ("archive/"); take it from data.pkl.
  std::string prefix;
  bool found = false;
  for (const std::string& n : zip.Names()) {
    const size_t slash = n.find('/');
    if (slash != std::string::npos && n.compare(slash, std::string::npos, "/data.pkl") == 0) {
      prefix = n.substr(0, slash + 1);
      found = true;
      break;
    }
  }
  if (!found) throw MakeError(path, ": not a weights file (no data.pkl in the zip archive)");
  if (zip.Has(prefix + "byteorder")) {
    const std::string order = zip.Read(prefix + "byteorder", std::string::npos, 64);
    if (order != "little") throw MakeError(path, ": weights stored in byte order '", order, "' (only little-endian is supported)");
  }
  const std::string pkl = zip.Read(prefix + "data.pkl", std::string::npos, size_t{64} << 20);
  const ValuePtr root = Unpickler(pkl, zip, prefix, path).Run();
  if (root->kind != Value::kObject || root->items.size() != 2 || root->items[1]->kind != Value::kDict)
    throw MakeError(path, ": not a weights file (data.pkl does not hold a module with state)");
  WeightsFileContents out;
  bool has_format = false, has_config = false, has_metadata = false;
  std::set<std::string> names;
  const std::vector<ValuePtr>& kv = root->items[1]->items;
  for (size_t k = 0; k + 1 < kv.size(); k += 2) {
    if (kv[k]->kind != Value::kString) throw MakeError(path, ": weights file field with a non-string name");
    const std::string& key = kv[k]->s;
    const Value& v = *kv[k + 1];
    if (!names.insert(key).second) throw MakeError(path, ": weights file field '", key, "' appears twice");
    if (v.kind == Value::kTensor) {
      if (key.rfind("net.", 0) != 0) throw MakeError(path, ": tensor '", key, "' is not a network tensor (net.*)");
      NamedTensor t = v.tensor;
      t.name = key.substr(4);
      out.tensors.push_back(std::move(t));
      continue;
    }
    if (v.kind != Value::kString)
      throw MakeError(path, ": field '", key, "' is a ", KindName(v.kind), " (a weights file holds strings and float32 tensors only)");
    if (key == "format") out.format = v.s, has_format = true;
    else if (key == "config") out.config = v.s, has_config = true;
    else if (key == "metadata") out.metadata = v.s, has_metadata = true;
    else if (key == "weights_crc32") out.checksum = v.s, out.has_checksum = true;
    else throw MakeError(path, ": unknown string field '", key, "' in a weights file");
  }
  if (!has_format) throw MakeError(path, ": field 'format' is missing or not a string");
  if (!has_config) throw MakeError(path, ": field 'config' is missing or not a string");
  if (!has_metadata) throw MakeError(path, ": field 'metadata' is missing or not a string");
  return out;
}

WeightsFileContents ReadWeightsFileNoTorch(const std::string& path) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  return ParseWeightsFile(bytes.data(), bytes.size(), path);
}

uint32_t NamedTensorsChecksum(const NamedTensors& tensors, const std::vector<std::string>& texts) {
  uint32_t crc = 0;
  for (const std::string& t : texts) crc = Crc32(t.data(), t.size(), crc);
  for (const NamedTensor& t : tensors) {
    crc = Crc32(t.name.data(), t.name.size(), crc);
    crc = Crc32(t.data.data(), t.data.size() * sizeof(float), crc);
  }
  return crc;
}

void CheckStoredWeightsChecksum(const std::string* stored, uint32_t actual, const std::string& path) {
  if (!stored) {
    static std::mutex mu;
    static std::set<std::string> warned;
    std::lock_guard<std::mutex> lock(mu);
    if (warned.insert(path).second)
      Warn(path + ": weights file without a checksum (written before checksums were stored): corruption cannot be detected; "
                  "`glamr model checksum --write " + path + "` adds one");
    return;
  }
  if (*stored != Crc32Hex(actual))
    throw MakeError(path, ": weights checksum mismatch (the file records ", *stored, ", its weights give ", Crc32Hex(actual),
                    "): the file is corrupt; restore it (git checkout, a backup) or retrain");
}

void VerifyWeightsFileChecksum(const WeightsFileContents& f, const std::string& path) {
  CheckStoredWeightsChecksum(f.has_checksum ? &f.checksum : nullptr, NamedTensorsChecksum(f.tensors, {f.format, f.config, f.metadata}),
                             path);
}

const NamedTensor& FindTensor(const NamedTensors& tensors, const std::string& name, const std::vector<int64_t>& shape,
                              const std::string& path) {
  for (const NamedTensor& t : tensors) {
    if (t.name != name) continue;
    if (t.shape != shape) {
      NamedTensor want;
      want.shape = shape;
      throw MakeError(path, ": tensor 'net.", name, "' has shape ", t.ShapeString(), ", the network expects ", want.ShapeString());
    }
    return t;
  }
  throw MakeError(path, ": tensor 'net.", name, "' is missing (checkpoint of another network or size?)");
}

}  // namespace glamr::nn
