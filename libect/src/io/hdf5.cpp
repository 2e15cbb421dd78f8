#include "hdf5.hpp"

#include <hdf5_hl.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <limits>
#include <mutex>

#include "ect/core/error.hpp"
#include "ect/version.hpp"

namespace ect::io::h5 {
namespace {

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "floating point";
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ENUM: return "enum";
    case H5T_VLEN: return "variable-length";
    case H5T_ARRAY: return "array";
    case H5T_REFERENCE: return "reference";
    default: return "other";
  }
}

std::vector<std::string> split_path(const std::string& rel) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : rel) {
    if (c == '/') {
      if (!cur.empty()) parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) parts.push_back(cur);
  return parts;
}

// Variable-length UTF-8 string type (caller owns the returned Id).
Id vlen_string_type() {
  Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

Id simple_space(const std::vector<hsize_t>& dims, const std::vector<hsize_t>* maxdims = nullptr) {
  if (dims.empty()) return Id(H5Screate(H5S_SCALAR));
  return Id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims ? maxdims->data() : nullptr));
}

// Strips padding of a fixed-length string read from a file.
std::string fixed_string(const char* data, std::size_t size, H5T_str_t pad) {
  std::string s(data, size);
  const auto nul = s.find('\0');
  if (nul != std::string::npos) s.resize(nul);
  if (pad == H5T_STR_SPACEPAD)
    while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

}  // namespace

void silence_error_stack() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

bool Id::reset() noexcept {
  if (id_ < 0) return true;
  herr_t rc = 0;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: rc = H5Fclose(id_); break;
    case H5I_GROUP: rc = H5Gclose(id_); break;
    case H5I_DATATYPE: rc = H5Tclose(id_); break;
    case H5I_DATASPACE: rc = H5Sclose(id_); break;
    case H5I_DATASET: rc = H5Dclose(id_); break;
    case H5I_ATTR: rc = H5Aclose(id_); break;
    case H5I_GENPROP_LST: rc = H5Pclose(id_); break;
    default: rc = H5Idec_ref(id_) < 0 ? -1 : 0; break;
  }
  id_ = H5I_INVALID_HID;
  return rc >= 0;
}

// ---- Node: naming ----------------------------------------------------------

std::string Node::where() const { return "file " + file_ + ": " + path_; }

std::string Node::child_path(const std::string& rel) const {
  if (!rel.empty() && rel.front() == '/') return rel;
  return path_ == "/" ? "/" + rel : path_ + "/" + rel;
}

bool Node::is_dataset() const { return H5Iget_type(id()) == H5I_DATASET; }

// ---- Node: links -----------------------------------------------------------

bool Node::has(const std::string& rel) const {
  const bool absolute = !rel.empty() && rel.front() == '/';
  std::string prefix = absolute ? "/" : "";
  for (const auto& part : split_path(rel)) {
    prefix += (prefix.empty() || prefix == "/" ? "" : "/") + part;
    if (H5Lexists(id(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  // A dangling soft link exists as a link but not as an object.
  return H5Oexists_by_name(id(), rel.c_str(), H5P_DEFAULT) > 0;
}

bool Node::has_group(const std::string& rel) const {
  if (!has(rel)) return false;
  H5O_info_t info;
  if (H5Oget_info_by_name2(id(), rel.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return false;
  return info.type == H5O_TYPE_GROUP;
}

bool Node::has_dataset(const std::string& rel) const {
  if (!has(rel)) return false;
  H5O_info_t info;
  if (H5Oget_info_by_name2(id(), rel.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return false;
  return info.type == H5O_TYPE_DATASET;
}

Node Node::open_group(const std::string& rel) const {
  if (!has_group(rel)) throw DataError("file " + file_ + ": missing group " + child_path(rel));
  Id g(H5Gopen2(id(), rel.c_str(), H5P_DEFAULT));
  if (!g.valid()) throw DataError("file " + file_ + ": cannot open group " + child_path(rel) + " (corrupt?)");
  return Node(std::move(g), file_, child_path(rel));
}

Node Node::open_dataset(const std::string& rel) const {
  if (!has_dataset(rel)) throw DataError("file " + file_ + ": missing dataset " + child_path(rel));
  Id d(H5Dopen2(id(), rel.c_str(), H5P_DEFAULT));
  if (!d.valid()) throw DataError("file " + file_ + ": cannot open dataset " + child_path(rel) + " (corrupt?)");
  return Node(std::move(d), file_, child_path(rel));
}

Node Node::create_group(const std::string& name, bool track_order) const {
  Id gcpl(H5Pcreate(H5P_GROUP_CREATE));
  if (track_order) {
    H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
    H5Pset_attr_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  }
  Id g(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT));
  if (!g.valid()) throw Error("file " + file_ + ": cannot create group " + child_path(name));
  return Node(std::move(g), file_, child_path(name));
}

std::vector<std::string> Node::children() const {
  H5G_info_t info;
  if (H5Gget_info(id(), &info) < 0) throw DataError(where() + ": cannot list group (corrupt?)");
  for (H5_index_t index : {H5_INDEX_CRT_ORDER, H5_INDEX_NAME}) {
    std::vector<std::string> names;
    bool ok = true;
    for (hsize_t i = 0; i < info.nlinks && ok; ++i) {
      const ssize_t len = H5Lget_name_by_idx(id(), ".", index, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (len < 0) {
        ok = false;
        break;
      }
      std::string name(static_cast<std::size_t>(len) + 1, '\0');
      H5Lget_name_by_idx(id(), ".", index, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT);
      name.resize(static_cast<std::size_t>(len));
      names.push_back(name);
    }
    if (ok) return names;
  }
  throw DataError(where() + ": cannot list group (corrupt?)");
}

// ---- Node: attributes ------------------------------------------------------

bool Node::has_attr(const std::string& name) const { return H5Aexists(id(), name.c_str()) > 0; }

std::vector<std::string> Node::attr_names() const {
  H5O_info_t info;
  if (H5Oget_info2(id(), &info, H5O_INFO_NUM_ATTRS) < 0) throw DataError(where() + ": cannot list attributes");
  for (H5_index_t index : {H5_INDEX_CRT_ORDER, H5_INDEX_NAME}) {
    std::vector<std::string> names;
    bool ok = true;
    for (hsize_t i = 0; i < info.num_attrs; ++i) {
      const ssize_t len = H5Aget_name_by_idx(id(), ".", index, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (len < 0) {
        ok = false;
        break;
      }
      std::string name(static_cast<std::size_t>(len) + 1, '\0');
      H5Aget_name_by_idx(id(), ".", index, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT);
      name.resize(static_cast<std::size_t>(len));
      names.push_back(name);
    }
    if (ok) return names;
  }
  throw DataError(where() + ": cannot list attributes (corrupt?)");
}

void Node::write_attr(const std::string& name, hid_t storage, hid_t memory, const void* data,
                      const std::vector<hsize_t>& dims) const {
  if (has_attr(name)) H5Adelete(id(), name.c_str());
  Id space = simple_space(dims);
  Id attr(H5Acreate2(id(), name.c_str(), storage, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || H5Awrite(attr.get(), memory, data) < 0)
    throw Error(where() + ": cannot write attribute '" + name + "'");
}

void Node::set_attr(const std::string& name, const std::string& value) const {
  Id type = vlen_string_type();
  const char* p = value.c_str();
  write_attr(name, type.get(), type.get(), &p, {});
}

void Node::set_attr(const std::string& name, double value) const {
  write_attr(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, {});
}

void Node::set_attr_int32(const std::string& name, long long value) const {
  if (value < std::numeric_limits<std::int32_t>::min() || value > std::numeric_limits<std::int32_t>::max())
    throw Error(where() + ": attribute '" + name + "' = " + std::to_string(value) + " does not fit in int32");
  const std::int32_t v = static_cast<std::int32_t>(value);
  write_attr(name, H5T_STD_I32LE, H5T_NATIVE_INT32, &v, {});
}

void Node::set_attr_int64(const std::string& name, long long value) const {
  const std::int64_t v = value;
  write_attr(name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, {});
}

void Node::set_attr(const std::string& name, const std::vector<double>& values) const {
  write_attr(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), {values.size()});
}

void Node::set_attr_int64(const std::string& name, const std::vector<long long>& values) const {
  std::vector<std::int64_t> v(values.begin(), values.end());
  write_attr(name, H5T_STD_I64LE, H5T_NATIVE_INT64, v.data(), {v.size()});
}

void Node::set_attr(const std::string& name, const std::vector<std::string>& values) const {
  Id type = vlen_string_type();
  std::vector<const char*> p;
  for (const auto& s : values) p.push_back(s.c_str());
  write_attr(name, type.get(), type.get(), p.data(), {values.size()});
}

Id Node::open_attr(const std::string& name) const {
  if (!has_attr(name)) throw DataError(where() + ": missing attribute '" + name + "'");
  Id a(H5Aopen(id(), name.c_str(), H5P_DEFAULT));
  if (!a.valid()) throw DataError(where() + ": cannot open attribute '" + name + "' (corrupt?)");
  return a;
}

namespace {

struct AttrInfo {
  Id type;
  Id space;
  H5T_class_t cls;
  hssize_t count;
};

AttrInfo attr_info(const Id& a) {
  AttrInfo i{Id(H5Aget_type(a.get())), Id(H5Aget_space(a.get())), H5T_NO_CLASS, 0};
  i.cls = H5Tget_class(i.type.get());
  i.count = H5Sget_simple_extent_npoints(i.space.get());
  return i;
}

}  // namespace

std::vector<std::string> Node::attr_strings(const std::string& name) const {
  Id a = open_attr(name);
  AttrInfo info = attr_info(a);
  if (info.cls != H5T_STRING)
    throw DataError(where() + ": attribute '" + name + "' has type class " + class_name(info.cls) +
                    ", expected string");
  const std::size_t n = static_cast<std::size_t>(std::max<hssize_t>(info.count, 0));
  std::vector<std::string> out;
  if (n == 0) return out;
  if (H5Tis_variable_str(info.type.get()) > 0) {
    std::vector<char*> buf(n, nullptr);
    if (H5Aread(a.get(), info.type.get(), buf.data()) < 0)
      throw DataError(where() + ": cannot read attribute '" + name + "' (corrupt?)");
    for (char* s : buf) out.emplace_back(s ? s : "");
    H5Dvlen_reclaim(info.type.get(), info.space.get(), H5P_DEFAULT, buf.data());
  } else {
    const std::size_t size = H5Tget_size(info.type.get());
    std::vector<char> buf(n * size + 1, '\0');
    if (H5Aread(a.get(), info.type.get(), buf.data()) < 0)
      throw DataError(where() + ": cannot read attribute '" + name + "' (corrupt?)");
    const H5T_str_t pad = H5Tget_strpad(info.type.get());
    for (std::size_t i = 0; i < n; ++i) out.push_back(fixed_string(buf.data() + i * size, size, pad));
  }
  return out;
}

std::string Node::attr_string(const std::string& name) const {
  auto v = attr_strings(name);
  if (v.size() != 1)
    throw DataError(where() + ": attribute '" + name + "' has " + std::to_string(v.size()) +
                    " elements, expected one string");
  return v.front();
}

std::vector<double> Node::attr_doubles(const std::string& name) const {
  Id a = open_attr(name);
  AttrInfo info = attr_info(a);
  if (info.cls != H5T_FLOAT && info.cls != H5T_INTEGER)
    throw DataError(where() + ": attribute '" + name + "' has type class " + class_name(info.cls) +
                    ", expected a number");
  std::vector<double> out(static_cast<std::size_t>(std::max<hssize_t>(info.count, 0)));
  if (!out.empty() && H5Aread(a.get(), H5T_NATIVE_DOUBLE, out.data()) < 0)
    throw DataError(where() + ": cannot read attribute '" + name + "' (corrupt?)");
  return out;
}

std::vector<long long> Node::attr_ints(const std::string& name) const {
  Id a = open_attr(name);
  AttrInfo info = attr_info(a);
  if (info.cls != H5T_INTEGER)
    throw DataError(where() + ": attribute '" + name + "' has type class " + class_name(info.cls) +
                    ", expected integer");
  std::vector<std::int64_t> buf(static_cast<std::size_t>(std::max<hssize_t>(info.count, 0)));
  if (!buf.empty() && H5Aread(a.get(), H5T_NATIVE_INT64, buf.data()) < 0)
    throw DataError(where() + ": cannot read attribute '" + name + "' (corrupt?)");
  return std::vector<long long>(buf.begin(), buf.end());
}

double Node::attr_double(const std::string& name) const {
  auto v = attr_doubles(name);
  if (v.size() != 1)
    throw DataError(where() + ": attribute '" + name + "' has " + std::to_string(v.size()) +
                    " elements, expected one number");
  return v.front();
}

long long Node::attr_int(const std::string& name) const {
  auto v = attr_ints(name);
  if (v.size() != 1)
    throw DataError(where() + ": attribute '" + name + "' has " + std::to_string(v.size()) +
                    " elements, expected one integer");
  return v.front();
}

// ---- Node: datasets --------------------------------------------------------

Node Node::write_raw(const std::string& name, hid_t storage, hid_t memory, const void* data,
                     const std::vector<hsize_t>& dims, const Layout& layout) const {
  const std::string path = child_path(name);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  std::vector<hsize_t> maxdims = dims;
  if (!layout.chunk.empty()) {
    if (layout.chunk.size() != dims.size())
      throw Error("file " + file_ + ": " + path + ": chunk rank differs from dataset rank");
    std::vector<hsize_t> chunk = layout.chunk;
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      // A chunk may not exceed a fixed dimension, nor be empty.
      if (i > 0 && chunk[i] > dims[i]) chunk[i] = dims[i];
      if (chunk[i] == 0) chunk[i] = 1;
    }
    maxdims[0] = H5S_UNLIMITED;
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    if (layout.deflate_level > 0) {
      // Byte shuffling groups the exponent bytes of floats and roughly doubles
      // the deflate ratio; both filters are built into every HDF5 reader.
      H5Pset_shuffle(dcpl.get());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(layout.deflate_level));
    }
  }
  Id space = simple_space(dims, &maxdims);
  Id ds(H5Dcreate2(id(), name.c_str(), storage, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
  if (!ds.valid()) throw Error("file " + file_ + ": cannot create dataset " + path);
  hsize_t count = 1;
  for (auto d : dims) count *= d;
  if (data && count > 0 && H5Dwrite(ds.get(), memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw Error("file " + file_ + ": cannot write dataset " + path);
  return Node(std::move(ds), file_, path);
}

void Node::write_chunk(const std::vector<hsize_t>& offset, const void* bytes, std::size_t size) const {
  if (H5Dwrite_chunk(id(), H5P_DEFAULT, 0u, offset.data(), size, bytes) < 0)
    throw Error(where() + ": cannot write chunk at frame " + std::to_string(offset.empty() ? 0 : offset[0]));
}

std::vector<hsize_t> Node::shape() const {
  Id space(H5Dget_space(id()));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw DataError(where() + ": cannot read dataset shape (corrupt?)");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

H5T_class_t Node::type_class() const {
  Id type(H5Dget_type(id()));
  return H5Tget_class(type.get());
}

hsize_t Node::element_count() const {
  hsize_t n = 1;
  for (auto d : shape()) n *= d;
  return n;
}

void Node::check_class(H5T_class_t wanted) const {
  const H5T_class_t c = type_class();
  if (c != wanted)
    throw DataError(where() + ": dataset has type class " + class_name(c) + ", expected " + class_name(wanted));
}

void Node::read_into(hid_t memory, void* out) const {
  if (element_count() == 0) return;
  if (H5Dread(id(), memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
    throw DataError(where() + ": cannot read dataset (truncated or corrupt?)");
}

void Node::rows_io(hsize_t begin, hsize_t count, hid_t memory, void* data, bool write) const {
  std::vector<hsize_t> dims = shape();
  if (dims.empty() || begin + count > dims[0]) {
    const std::string msg = where() + ": rows [" + std::to_string(begin) + ", " + std::to_string(begin + count) +
                            ") outside the dataset's " + (dims.empty() ? "0" : std::to_string(dims[0])) + " rows";
    if (write) throw Error(msg);
    throw DataError(msg);
  }
  if (count == 0) return;
  Id fspace(H5Dget_space(id()));
  std::vector<hsize_t> start(dims.size(), 0), cnt = dims;
  start[0] = begin;
  cnt[0] = count;
  H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, cnt.data(), nullptr);
  Id mspace = simple_space(cnt);
  if (write) {
    if (H5Dwrite(id(), memory, mspace.get(), fspace.get(), H5P_DEFAULT, data) < 0)
      throw Error(where() + ": cannot write rows");
  } else if (H5Dread(id(), memory, mspace.get(), fspace.get(), H5P_DEFAULT, data) < 0) {
    throw DataError(where() + ": cannot read rows (truncated or corrupt?)");
  }
}

// ---- files -----------------------------------------------------------------

Node open_file(const std::string& path) {
  silence_error_stack();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw DataError("file " + path + ": does not exist");
  if (std::filesystem::is_directory(path, ec)) throw DataError("file " + path + ": is a directory");
  Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) throw DataError("file " + path + ": cannot open as HDF5 (truncated or corrupt?)");
  return Node(std::move(f), path, "/");
}

void write_file_atomic(const std::string& path, const std::function<void(const Node& root)>& body) {
  silence_error_stack();
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  std::error_code ec;
  try {
    // Strong close: closing the file closes every object still open in it,
    // so the bytes are complete on disk before the rename.
    Id fapl(H5Pcreate(H5P_FILE_ACCESS));
    H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
    Id f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()));
    if (!f.valid())
      throw Error("file " + path + ": cannot create temporary file " + tmp +
                  " (directory missing or not writable?)");
    {
      Node root(std::move(f), path, "/");
      body(root);
      if (H5Fflush(root.id(), H5F_SCOPE_GLOBAL) < 0) throw Error("file " + path + ": cannot flush to disk");
    }  // closes the file
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw Error("file " + path + ": cannot rename temporary " + tmp + " into place: " + ec.message());
  } catch (const Error&) {
    std::filesystem::remove(tmp, ec);
    throw;
  } catch (const std::exception& e) {
    std::filesystem::remove(tmp, ec);
    throw Error("file " + path + ": " + e.what());
  }
}

void commit_streamed_file(std::optional<Node>& root, const std::string& tmp, const std::string& path) {
  if (H5Fflush(root->id(), H5F_SCOPE_GLOBAL) < 0) throw Error("file " + path + ": cannot flush to disk");
  // Closing writes the file's last metadata; a failure must not be renamed into place.
  if (!root->close()) throw Error("file " + path + ": cannot close the temporary " + tmp + " (disk full?)");
  root.reset();
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error("file " + path + ": cannot rename temporary " + tmp + " into place: " + ec.message());
}

std::string utc_now_iso8601() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void write_format_header(const Node& root, const std::string& format, int version) {
  root.set_attr("format", format);
  root.set_attr_int32("format_version", version);
  root.set_attr("toolkit_version", std::string(ect::kVersion));
  root.set_attr("created", utc_now_iso8601());
}

void check_format_header(const Node& root, const std::string& format, int version, const std::string& kind) {
  if (!root.has_attr("format"))
    throw DataError("file " + root.file() + ": not a libect " + kind + " (no 'format' attribute on /)");
  std::string found;
  try {
    found = root.attr_string("format");
  } catch (const DataError&) {
    throw DataError("file " + root.file() + ": not a libect " + kind + " ('format' attribute is not a string)");
  }
  if (found != format)
    throw DataError("file " + root.file() + ": not a libect " + kind + " (format = '" + found + "', expected '" +
                    format + "')");
  const long long v = root.attr_int("format_version");
  if (v != version)
    throw DataError("file " + root.file() + ": format_version = " + std::to_string(v) + " of " + format +
                    " is not supported by libect " + ect::kVersion + " (supported: " + std::to_string(version) + ")");
}

}  // namespace ect::io::h5
