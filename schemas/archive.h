#ifndef DEMOPLAN_SCHEMAS_ARCHIVE_H_
#define DEMOPLAN_SCHEMAS_ARCHIVE_H_

// Each artifact type lists its datasets and meta keys once, in
//
//   template <class Archive> void Serialize(Archive& ar);
//
// and three archives walk that list: WriteArchive puts every field into an
// Artifact, ReadArchive validates an Artifact against the list and takes the
// fields out, SchemaArchive records the list (dtype, declared shape, whether
// optional, description) as the type's schema. The schema drives validation
// (schemas/schema.h) and is the text of schemas/defs/<type>.v<N>.json.
//
// A field is a plain value (std::vector of an element type, Eigen vector or
// matrix, or a JSON-convertible meta value) or one of the adapters below,
// which say how a field of the in-memory type maps onto a dataset: a column
// over a list of records, rows concatenated over records and indexed by an
// offsets dataset, a flat vector with a grid's shape, and so on.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "schemas/artifact.h"

namespace demoplan {

// One dimension of a declared shape: a symbol that every dataset using it
// must agree on ("N", "P+1" for one more than P, "*" for any), or a size.
struct Dim {
  Dim(const char* symbol) : value(symbol) {}  // NOLINT: a shape reads {"N", 2}
  Dim(int size) : value(size) {}              // NOLINT
  nlohmann::json value;
};
using Shape = std::vector<Dim>;

struct DatasetSpec {
  std::string name;  // may end in "*": any dataset below that prefix
  DType dtype = DType::kFloat64;
  Shape shape;
  std::string description;
  bool optional = false;
};

struct MetaSpec {
  std::string key;
  std::string description;
  bool required = true;
};

// A type's schema, in the order its Serialize lists the fields.
struct SchemaSpec {
  std::string type;
  int version = 0;
  std::string description;
  std::vector<DatasetSpec> datasets;
  std::vector<MetaSpec> meta;
};

// The schema as the validator reads it: {type, version, description,
// datasets: [{name, dtype, shape, optional?, description}], meta: {required,
// description}}.
nlohmann::json SchemaJson(const SchemaSpec& spec);
// The same as the text of schemas/defs/<type>.v<version>.json: one dataset a
// line, meta descriptions in the order they are listed.
std::string SchemaDefsText(const SchemaSpec& spec);

namespace archive {

// ---------------------------------------------------------------------------
// How a dataset field is written, read and typed: DatasetIo<T> for each
// field type T, with
//   static constexpr DType kDType;
//   static void Write(Artifact&, const std::string& name, const T&);
//   template <class Reader> static void Read(Reader&, const std::string& name, T&);

template <class T> struct DatasetIo;

template <class E> constexpr DType DTypeOf();
template <> constexpr DType DTypeOf<double>() { return DType::kFloat64; }
template <> constexpr DType DTypeOf<float>() { return DType::kFloat32; }
template <> constexpr DType DTypeOf<std::int64_t>() { return DType::kInt64; }
template <> constexpr DType DTypeOf<std::int32_t>() { return DType::kInt32; }
template <> constexpr DType DTypeOf<std::uint8_t>() { return DType::kUInt8; }
template <> constexpr DType DTypeOf<std::string>() { return DType::kString; }

template <class E>
std::vector<E> GetElements(const Artifact& a, const std::string& name) {
  if constexpr (std::is_same_v<E, double>) return a.GetDoubles(name);
  if constexpr (std::is_same_v<E, std::int64_t>) return a.GetInts(name);
  if constexpr (std::is_same_v<E, std::int32_t>) return a.GetInt32s(name);
  if constexpr (std::is_same_v<E, std::uint8_t>) return a.GetBytes(name);
  if constexpr (std::is_same_v<E, std::string>) return a.GetStrings(name);
}

template <class E>
struct DatasetIo<std::vector<E>> {
  static constexpr DType kDType = DTypeOf<E>();
  static void Write(Artifact& a, const std::string& name, const std::vector<E>& v) {
    a.Set(name, Array{{static_cast<std::int64_t>(v.size())}, v});
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, std::vector<E>& v) {
    v = GetElements<E>(r.artifact(), name);
  }
};

template <>
struct DatasetIo<Eigen::VectorXd> {
  static constexpr DType kDType = DType::kFloat64;
  static void Write(Artifact& a, const std::string& name, const Eigen::VectorXd& v) {
    a.PutVector(name, v);
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, Eigen::VectorXd& v) {
    v = r.artifact().GetVector(name);
  }
};

template <>
struct DatasetIo<Eigen::MatrixXd> {
  static constexpr DType kDType = DType::kFloat64;
  static void Write(Artifact& a, const std::string& name, const Eigen::MatrixXd& m) {
    a.PutMatrix(name, m);
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, Eigen::MatrixXd& m) {
    m = r.artifact().GetMatrix(name);
  }
};

// A point, stored as 2 values.
template <>
struct DatasetIo<Eigen::Vector2d> {
  static constexpr DType kDType = DType::kFloat64;
  static void Write(Artifact& a, const std::string& name, const Eigen::Vector2d& v) {
    a.PutDoubles(name, {v.x(), v.y()});
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, Eigen::Vector2d& v) {
    const auto values = r.artifact().GetDoubles(name);
    if (values.size() != 2) r.Fail(name + " must hold 2 values");
    v = Eigen::Vector2d(values[0], values[1]);
  }
};

template <>
struct DatasetIo<Eigen::MatrixX2d> {
  static constexpr DType kDType = DType::kFloat64;
  static void Write(Artifact& a, const std::string& name, const Eigen::MatrixX2d& m) {
    a.PutMatrix(name, m);
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, Eigen::MatrixX2d& m) {
    const Eigen::MatrixXd any = r.artifact().GetMatrix(name);
    if (any.cols() != 2) r.Fail("dataset '" + name + "' must have 2 columns");
    m = any;
  }
};

template <>
struct DatasetIo<Eigen::MatrixXf> {
  static constexpr DType kDType = DType::kFloat32;
  static void Write(Artifact& a, const std::string& name, const Eigen::MatrixXf& m) {
    a.PutMatrixF(name, m);
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, Eigen::MatrixXf& m) {
    m = r.artifact().GetMatrixF(name);
  }
};

// How many entries (rows of a matrix, elements of a vector) a value holds.
template <class M>
std::int64_t Entries(const M& m) {
  if constexpr (requires { m.rows(); }) {
    return static_cast<std::int64_t>(m.rows());
  } else {
    return static_cast<std::int64_t>(m.size());
  }
}

// The element type a record member is stored as.
template <class M> struct Stored { using type = M; };
template <> struct Stored<bool> { using type = std::uint8_t; };
template <> struct Stored<int> { using type = std::int64_t; };

}  // namespace archive

// ---------------------------------------------------------------------------
// Adapters.

// A flat vector stored with a shape (a grid's {ny, nx}).
template <class E>
struct Shaped {
  std::vector<E>* values;
  std::vector<std::int64_t> shape;
};
template <class E>
Shaped<E> WithShape(const std::vector<E>& values, std::vector<std::int64_t> shape) {
  return {const_cast<std::vector<E>*>(&values), std::move(shape)};
}

// Fixed-size rows (triangles, index pairs) stored as an n x K dataset.
template <class E, std::size_t K>
struct FixedRows {
  std::vector<std::array<E, K>>* rows;
};
template <class E, std::size_t K>
FixedRows<E, K> AsRows(const std::vector<std::array<E, K>>& rows) {
  return {const_cast<std::vector<std::array<E, K>>*>(&rows)};
}

// One member of every record, one entry per record.
template <class Rec, class M>
struct Column {
  std::vector<Rec>* records;
  M Rec::*member;
};
template <class Rec, class M>
Column<Rec, M> ColumnOf(const std::vector<Rec>& records, M Rec::*member) {
  return {const_cast<std::vector<Rec>*>(&records), member};
}

// A vector member of every record as one row of a records x width matrix.
// With `nan_when_absent`, a record whose member is not `width` long is
// written as a row of NaN and read back empty; otherwise it is a logic error.
template <class Rec, class M>
struct RowColumn {
  std::vector<Rec>* records;
  M Rec::*member;
  std::int64_t width;
  bool nan_when_absent;
};
template <class Rec, class M>
RowColumn<Rec, M> RowsOf(const std::vector<Rec>& records, M Rec::*member, std::int64_t width,
                         bool nan_when_absent = false) {
  return {const_cast<std::vector<Rec>*>(&records), member, width, nan_when_absent};
}

// The start of every record's entries in a Ragged dataset, and one past the
// last: records + 1 values, from 0, never decreasing.
template <class Rec, class M>
struct Offsets {
  std::vector<Rec>* records;
  M Rec::*member;
};
template <class Rec, class M>
Offsets<Rec, M> OffsetsOf(const std::vector<Rec>& records, M Rec::*member) {
  return {const_cast<std::vector<Rec>*>(&records), member};
}

// A member of every record (matrix rows or vector elements), concatenated in
// record order; the `offsets` dataset says where each record's entries start.
// `width` is the column count of a matrix member (written when there are no
// rows at all).
template <class Rec, class M>
struct Ragged {
  std::vector<Rec>* records;
  M Rec::*member;
  std::string offsets;
  std::int64_t width;
};
template <class Rec, class M>
Ragged<Rec, M> Concatenated(const std::vector<Rec>& records, M Rec::*member, std::string offsets,
                            std::int64_t width = 1) {
  return {const_cast<std::vector<Rec>*>(&records), member, std::move(offsets), width};
}

// A field written as `written()` (a default filled in, a derived value; an
// Array to give it a shape) and read back into `value`.
template <class T, class F>
struct WrittenAs {
  T* value;
  F written;
};
template <class T, class F>
WrittenAs<T, F> WriteAs(const T& value, F written) {
  return {const_cast<T*>(&value), std::move(written)};
}

// A dataset with its own conversion: `to()` gives the T to write, `from(T)`
// takes it back.
template <class T, class To, class From>
struct ConvertedData {
  To to;
  From from;
};
template <class T, class To, class From>
ConvertedData<T, To, From> ConvertData(To to, From from) {
  return {std::move(to), std::move(from)};
}

// A meta value computed when writing (a count, a summary of the datasets)
// and not read back: `compute()` gives it.
template <class F>
struct Derived {
  F compute;
};
template <class F>
Derived<F> WriteOnly(F compute) {
  return {std::move(compute)};
}

// A meta value with its own conversion: `to()` gives the JSON to write,
// `from(json)` takes it back.
template <class To, class From>
struct Via {
  To to;
  From from;
};
template <class To, class From>
Via<To, From> Convert(To to, From from) {
  return {std::move(to), std::move(from)};
}

// A number that may be NaN, stored in meta as null (JSON has no NaN).
struct Nullable {
  double* value;
};
inline Nullable OrNull(const double& value) { return {const_cast<double*>(&value)}; }
inline nlohmann::json NumberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}
inline double NumberFrom(const nlohmann::json& j) {
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

namespace archive {

template <class E>
struct DatasetIo<Shaped<E>> {
  static constexpr DType kDType = DTypeOf<E>();
  static void Write(Artifact& a, const std::string& name, const Shaped<E>& f) {
    a.Set(name, Array{f.shape, *f.values});
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, Shaped<E>& f) {
    *f.values = GetElements<E>(r.artifact(), name);
  }
};

template <class E, std::size_t K>
struct DatasetIo<FixedRows<E, K>> {
  static constexpr DType kDType = DTypeOf<E>();
  static void Write(Artifact& a, const std::string& name, const FixedRows<E, K>& f) {
    std::vector<E> flat;
    flat.reserve(K * f.rows->size());
    for (const auto& row : *f.rows) flat.insert(flat.end(), row.begin(), row.end());
    a.Set(name, Array{{static_cast<std::int64_t>(f.rows->size()), static_cast<std::int64_t>(K)},
                      std::move(flat)});
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, FixedRows<E, K>& f) {
    const std::vector<E> flat = GetElements<E>(r.artifact(), name);
    f.rows->clear();
    for (std::size_t i = 0; i + K <= flat.size(); i += K) {
      std::array<E, K> row;
      for (std::size_t k = 0; k < K; ++k) row[k] = flat[i + k];
      f.rows->push_back(row);
    }
  }
};

template <class Rec, class M>
struct DatasetIo<Column<Rec, M>> {
  using S = typename Stored<M>::type;
  static constexpr DType kDType = DTypeOf<S>();
  static void Write(Artifact& a, const std::string& name, const Column<Rec, M>& f) {
    std::vector<S> values;
    values.reserve(f.records->size());
    for (const Rec& rec : *f.records) values.push_back(static_cast<S>(rec.*f.member));
    DatasetIo<std::vector<S>>::Write(a, name, values);
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, Column<Rec, M>& f) {
    const std::vector<S> values = GetElements<S>(r.artifact(), name);
    r.Fit(*f.records, values.size(), name);
    for (std::size_t i = 0; i < values.size(); ++i) {
      if constexpr (std::is_same_v<M, bool>) {
        (*f.records)[i].*f.member = values[i] != 0;
      } else {
        (*f.records)[i].*f.member = static_cast<M>(values[i]);
      }
    }
  }
};

template <class Rec, class M>
struct DatasetIo<RowColumn<Rec, M>> {
  static constexpr DType kDType = DType::kFloat64;
  static void Write(Artifact& a, const std::string& name, const RowColumn<Rec, M>& f) {
    const auto n = static_cast<std::int64_t>(f.records->size());
    std::vector<double> values;
    values.reserve(static_cast<std::size_t>(n * f.width));
    for (const Rec& rec : *f.records) {
      const M& row = rec.*f.member;
      if (static_cast<std::int64_t>(row.size()) == f.width) {
        for (std::int64_t k = 0; k < f.width; ++k) values.push_back(row[k]);
      } else if (f.nan_when_absent) {
        values.insert(values.end(), static_cast<std::size_t>(f.width),
                      std::numeric_limits<double>::quiet_NaN());
      } else {
        throw std::logic_error("dataset '" + name + "': a row has " + std::to_string(row.size()) +
                               " values, expected " + std::to_string(f.width));
      }
    }
    a.Set(name, Array{{n, f.width}, std::move(values)});
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, RowColumn<Rec, M>& f) {
    const Eigen::MatrixXd m = r.artifact().GetMatrix(name);
    r.Fit(*f.records, static_cast<std::size_t>(m.rows()), name);
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (f.nan_when_absent && !m.row(i).allFinite()) continue;
      M& row = (*f.records)[static_cast<std::size_t>(i)].*f.member;
      if constexpr (requires { row.resize(0); }) row.resize(m.cols());
      if (static_cast<Eigen::Index>(row.size()) != m.cols()) {
        r.Fail("dataset '" + name + "' must have " + std::to_string(row.size()) + " columns");
      }
      for (Eigen::Index k = 0; k < m.cols(); ++k) row[k] = m(i, k);
    }
  }
};

template <class Rec, class M>
struct DatasetIo<Offsets<Rec, M>> {
  static constexpr DType kDType = DType::kInt64;
  static void Write(Artifact& a, const std::string& name, const Offsets<Rec, M>& f) {
    std::vector<std::int64_t> offsets{0};
    for (const Rec& rec : *f.records) offsets.push_back(offsets.back() + Entries(rec.*f.member));
    DatasetIo<std::vector<std::int64_t>>::Write(a, name, offsets);
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, Offsets<Rec, M>& f) {
    const auto offsets = r.artifact().GetInts(name);
    if (offsets.empty()) r.Fail("dataset '" + name + "' is empty; it holds one more value than records");
    r.Fit(*f.records, offsets.size() - 1, name);
  }
};

template <class M> struct ElementOf { using type = typename M::value_type; };
template <class S, int R, int C, int O, int MR, int MC>
struct ElementOf<Eigen::Matrix<S, R, C, O, MR, MC>> { using type = S; };
template <class M> constexpr bool kIsMatrix = false;
template <class S, int R, int C, int O, int MR, int MC>
constexpr bool kIsMatrix<Eigen::Matrix<S, R, C, O, MR, MC>> = C != 1;

template <class Rec, class M>
struct DatasetIo<Ragged<Rec, M>> {
  static constexpr bool kMatrix = kIsMatrix<M>;
  using Element = typename ElementOf<M>::type;
  static constexpr DType kDType = DTypeOf<Element>();

  static void Write(Artifact& a, const std::string& name, const Ragged<Rec, M>& f) {
    std::int64_t total = 0;
    for (const Rec& rec : *f.records) total += Entries(rec.*f.member);
    if constexpr (kMatrix) {
      Eigen::MatrixXd all(total, f.width);
      Eigen::Index row = 0;
      for (const Rec& rec : *f.records) {
        const M& m = rec.*f.member;
        if (m.rows() == 0) continue;
        if (m.cols() != f.width) {
          throw std::logic_error("dataset '" + name + "': a record has " +
                                 std::to_string(m.cols()) + " columns, expected " +
                                 std::to_string(f.width));
        }
        all.middleRows(row, m.rows()) = m;
        row += m.rows();
      }
      a.PutMatrix(name, all);
    } else {
      std::vector<Element> all;
      all.reserve(static_cast<std::size_t>(total));
      for (const Rec& rec : *f.records) {
        const M& v = rec.*f.member;
        for (std::int64_t i = 0; i < Entries(v); ++i) all.push_back(v[i]);
      }
      DatasetIo<std::vector<Element>>::Write(a, name, all);
    }
  }

  template <class Reader>
  static void Read(Reader& r, const std::string& name, Ragged<Rec, M>& f) {
    const auto offsets = r.artifact().GetInts(f.offsets);
    const Artifact& a = r.artifact();
    std::int64_t total = 0;
    Eigen::MatrixXd all;
    std::vector<Element> flat;
    if constexpr (kMatrix) {
      all = a.GetMatrix(name);
      total = all.rows();
      if (M::ColsAtCompileTime != Eigen::Dynamic && all.cols() != M::ColsAtCompileTime) {
        r.Fail("dataset '" + name + "' must have " + std::to_string(M::ColsAtCompileTime) +
               " columns");
      }
    } else {
      flat = GetElements<Element>(a, name);
      total = static_cast<std::int64_t>(flat.size());
    }
    bool ok = !offsets.empty() && offsets.front() == 0 && offsets.back() == total;
    for (std::size_t i = 0; ok && i + 1 < offsets.size(); ++i) ok = offsets[i] <= offsets[i + 1];
    if (!ok) {
      r.Fail("dataset '" + f.offsets + "' does not index the " + std::to_string(total) +
             " entries of dataset '" + name + "' (it must start at 0, never decrease and end at " +
             std::to_string(total) + ")");
    }
    r.Fit(*f.records, offsets.size() - 1, name);
    for (std::size_t i = 0; i + 1 < offsets.size(); ++i) {
      M& m = (*f.records)[i].*f.member;
      const auto begin = offsets[i], n = offsets[i + 1] - offsets[i];
      if constexpr (kMatrix) {
        m = all.middleRows(begin, n);
      } else if constexpr (requires { m.segment(0, 0); }) {
        m = Eigen::Map<const M>(flat.data() + begin, n);
      } else {
        m.assign(flat.begin() + begin, flat.begin() + begin + n);
      }
    }
  }
};

template <class T, class F>
struct DatasetIo<WrittenAs<T, F>> {
  static constexpr DType kDType = DatasetIo<T>::kDType;
  static void Write(Artifact& a, const std::string& name, const WrittenAs<T, F>& f) {
    auto written = f.written();
    if constexpr (std::is_same_v<decltype(written), Array>) {
      a.Set(name, std::move(written));
    } else {
      DatasetIo<decltype(written)>::Write(a, name, written);
    }
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, WrittenAs<T, F>& f) {
    DatasetIo<T>::Read(r, name, *f.value);
  }
};

template <class T, class To, class From>
struct DatasetIo<ConvertedData<T, To, From>> {
  static constexpr DType kDType = DatasetIo<T>::kDType;
  static void Write(Artifact& a, const std::string& name, const ConvertedData<T, To, From>& f) {
    DatasetIo<T>::Write(a, name, f.to());
  }
  template <class Reader>
  static void Read(Reader& r, const std::string& name, ConvertedData<T, To, From>& f) {
    T value;
    DatasetIo<T>::Read(r, name, value);
    f.from(std::move(value));
  }
};

// ---------------------------------------------------------------------------
// How a meta field is written and read: MetaIo<T>.

template <class T>
struct MetaIo {
  static nlohmann::json Write(const T& v) { return nlohmann::json(v); }
  static void Read(const nlohmann::json& j, T& v) { v = j.get<T>(); }
};
template <>
struct MetaIo<Nullable> {
  static nlohmann::json Write(const Nullable& f) { return NumberOrNull(*f.value); }
  static void Read(const nlohmann::json& j, Nullable& f) { *f.value = NumberFrom(j); }
};
template <class F>
struct MetaIo<Derived<F>> {
  static nlohmann::json Write(const Derived<F>& f) { return nlohmann::json(f.compute()); }
  static void Read(const nlohmann::json&, Derived<F>&) {}
};
template <class To, class From>
struct MetaIo<Via<To, From>> {
  static nlohmann::json Write(const Via<To, From>& f) { return f.to(); }
  static void Read(const nlohmann::json& j, Via<To, From>& f) { f.from(j); }
};
template <class T, class F>
struct MetaIo<WrittenAs<T, F>> {
  static nlohmann::json Write(const WrittenAs<T, F>& f) { return MetaIo<T>::Write(f.written()); }
  static void Read(const nlohmann::json& j, WrittenAs<T, F>& f) { MetaIo<T>::Read(j, *f.value); }
};

template <class T>
using Plain = std::remove_cvref_t<T>;

}  // namespace archive

// ---------------------------------------------------------------------------
// The archives. Each has the same five calls:
//   Data(name, field, shape, description)                  a dataset every artifact holds
//   OptionalData(name, field, written, shape, description) held when `written`; read when there
//   Each(prefix, map, shape, description)                  one uint8 dataset per map entry
//   Meta(key, field, description)                          a meta key every artifact holds
//   OptionalMeta(key, field, description, written = true)  a meta key that may be absent

class WriteArchive {
 public:
  explicit WriteArchive(Artifact& artifact) : artifact_(artifact) {}

  template <class T>
  void Data(const std::string& name, T&& field, const Shape&, const char*) {
    archive::DatasetIo<archive::Plain<T>>::Write(artifact_, name, field);
  }
  template <class T>
  void OptionalData(const std::string& name, T&& field, bool written, const Shape&, const char*) {
    if (written) archive::DatasetIo<archive::Plain<T>>::Write(artifact_, name, field);
  }
  void Each(const std::string& prefix, const std::map<std::string, std::vector<std::uint8_t>>& map,
            const Shape&, const char*) {
    for (const auto& [key, bytes] : map) artifact_.PutBytes(prefix + key, bytes);
  }
  template <class T>
  void Meta(const char* key, T&& field, const char*) {
    artifact_.meta()[key] = archive::MetaIo<archive::Plain<T>>::Write(field);
  }
  template <class T>
  void OptionalMeta(const char* key, T&& field, const char*, bool written = true) {
    if (written) Meta(key, std::forward<T>(field), nullptr);
  }

 private:
  Artifact& artifact_;
};

class ReadArchive {
 public:
  // Validates `artifact` against its type's schema first (throws InputError
  // naming the file and the dataset).
  explicit ReadArchive(const Artifact& artifact);

  const Artifact& artifact() const { return artifact_; }
  const std::string& where() const { return where_; }
  [[noreturn]] void Fail(const std::string& problem) const { throw InputError(where_, problem); }

  template <class T>
  void Data(const std::string& name, T&& field, const Shape&, const char*) {
    archive::DatasetIo<archive::Plain<T>>::Read(*this, name, field);
  }
  template <class T>
  void OptionalData(const std::string& name, T&& field, bool, const Shape&, const char*) {
    if (artifact_.Has(name)) archive::DatasetIo<archive::Plain<T>>::Read(*this, name, field);
  }
  void Each(const std::string& prefix, std::map<std::string, std::vector<std::uint8_t>>& map,
            const Shape&, const char*);
  template <class T>
  void Meta(const char* key, T&& field, const char*) {
    if (!artifact_.meta().contains(key)) Fail(std::string("meta key '") + key + "' is missing");
    ReadMeta(key, field);
  }
  template <class T>
  void OptionalMeta(const char* key, T&& field, const char*, bool = true) {
    if (artifact_.meta().contains(key)) ReadMeta(key, field);
  }

  // Sizes a list of records to a dataset's entry count the first time, and
  // checks every later dataset over the same records against it.
  template <class Rec>
  void Fit(std::vector<Rec>& records, std::size_t n, const std::string& name) {
    auto [it, first] = fitted_.emplace(&records, Fitted{n, name});
    if (first) {
      records.resize(n);
    } else if (it->second.count != n) {
      Fail("dataset '" + name + "' has " + std::to_string(n) + " entries, dataset '" +
           it->second.name + "' " + std::to_string(it->second.count));
    }
  }

 private:
  template <class F>
  void ReadMeta(const char* key, F& field) {
    try {
      archive::MetaIo<archive::Plain<F>>::Read(artifact_.meta().at(key), field);
    } catch (const nlohmann::json::exception&) {
      Fail(std::string("meta key '") + key + "' does not hold what the schema says");
    }
  }

  struct Fitted {
    std::size_t count;
    std::string name;
  };
  const Artifact& artifact_;
  std::string where_;
  std::map<const void*, Fitted> fitted_;
};

class SchemaArchive {
 public:
  SchemaArchive(std::string type, int version, std::string description) {
    spec_.type = std::move(type);
    spec_.version = version;
    spec_.description = std::move(description);
  }
  const SchemaSpec& spec() const { return spec_; }

  template <class T>
  void Data(const std::string& name, T&&, const Shape& shape, const char* description) {
    spec_.datasets.push_back({name, archive::DatasetIo<archive::Plain<T>>::kDType, shape,
                              description, false});
  }
  template <class T>
  void OptionalData(const std::string& name, T&&, bool, const Shape& shape,
                    const char* description) {
    spec_.datasets.push_back({name, archive::DatasetIo<archive::Plain<T>>::kDType, shape,
                              description, true});
  }
  void Each(const std::string& prefix, const std::map<std::string, std::vector<std::uint8_t>>&,
            const Shape& shape, const char* description) {
    spec_.datasets.push_back({prefix + "*", DType::kUInt8, shape, description, false});
  }
  template <class T>
  void Meta(const char* key, T&&, const char* description) {
    spec_.meta.push_back({key, description, true});
  }
  template <class T>
  void OptionalMeta(const char* key, T&&, const char* description, bool = true) {
    spec_.meta.push_back({key, description, false});
  }

 private:
  SchemaSpec spec_;
};

// For an artifact that holds one entry of a map (one method's graph or
// embedding): meta `key` names the entry, which the datasets then fill.
template <class Archive, class Map>
typename Map::mapped_type& SingleEntry(Archive& ar, Map& map, const char* key,
                                       const char* description) {
  std::string name = map.empty() ? std::string() : map.begin()->first;
  ar.Meta(key, name, description);
  // find, not operator[], when writing: a const value may be written from
  // several threads at once.
  const auto it = map.find(name);
  return it != map.end() ? it->second : map[name];
}

// The three uses of a type's field list. T has kType, kVersion, kDescription
// and Serialize.
template <class T>
Artifact WriteFields(const T& value) {
  Artifact a(T::kType, T::kVersion);
  WriteArchive ar(a);
  // Serialize lists the fields for every archive; this one only reads them.
  const_cast<T&>(value).Serialize(ar);
  return a;
}

// Refuses an artifact of another type, validates it and reads the fields.
template <class T>
T ReadFields(const Artifact& artifact) {
  if (artifact.type() != T::kType) {
    throw InputError(artifact.source(), "is a '" + artifact.type() + "' artifact, expected '" +
                                            T::kType + "'");
  }
  ReadArchive ar(artifact);
  T value;
  value.Serialize(ar);
  return value;
}

template <class T>
SchemaSpec DescribeFields() {
  SchemaArchive ar(T::kType, T::kVersion, T::kDescription);
  T value;
  value.Serialize(ar);
  return ar.spec();
}

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_ARCHIVE_H_
