// A label file's stored voxels to coxa's labels on the file's own grid: a voxel is femur (2)
// when its femur layer holds the femur's label value, else pelvis (1) when its pelvis layer
// holds the pelvis's value, else background. On the way it counts every label value per layer,
// for the message that says what the file holds when the bones looked for are absent.
#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "coxa/error.hpp"
#include "segmentation/label_import_detail.hpp"

namespace coxa::labelfile {

std::size_t bytes_of(ComponentType type) {
  switch (type) {
    case ComponentType::u8:
    case ComponentType::i8: return 1;
    case ComponentType::u16:
    case ComponentType::i16: return 2;
    case ComponentType::u32:
    case ComponentType::i32:
    case ComponentType::f32: return 4;
    case ComponentType::u64:
    case ComponentType::i64:
    case ComponentType::f64: return 8;
  }
  return 0;
}

const char* name_of(ComponentType type) {
  switch (type) {
    case ComponentType::u8: return "uint8";
    case ComponentType::i8: return "int8";
    case ComponentType::u16: return "uint16";
    case ComponentType::i16: return "int16";
    case ComponentType::u32: return "uint32";
    case ComponentType::i32: return "int32";
    case ComponentType::u64: return "uint64";
    case ComponentType::i64: return "int64";
    case ComponentType::f32: return "float32";
    case ComponentType::f64: return "float64";
  }
  return "?";
}

namespace {

namespace fs = std::filesystem;

// Counts of each label value: a table for 8- and 16-bit types, else runs (label volumes are
// long runs of one value) flushed into a map.
class ValueCounter {
 public:
  ValueCounter(std::int64_t lowest, std::int64_t highest) {
    if (highest - lowest < 65536) {
      offset_ = lowest;
      table_.assign(static_cast<std::size_t>(highest - lowest + 1), 0);
    }
  }
  void add(std::int64_t value) {
    if (!table_.empty()) {
      ++table_[static_cast<std::size_t>(value - offset_)];
    } else if (value == run_value_) {
      ++run_count_;
    } else {
      flush();
      run_value_ = value;
      run_count_ = 1;
    }
  }
  std::map<std::int64_t, std::int64_t> counts() {
    flush();
    for (std::size_t i = 0; i < table_.size(); ++i)
      if (table_[i] > 0) map_[offset_ + static_cast<std::int64_t>(i)] += table_[i];
    table_.clear();
    map_.erase(0);
    return map_;
  }

 private:
  void flush() {
    if (run_count_ > 0) map_[run_value_] += run_count_;
    run_count_ = 0;
  }
  std::vector<std::int64_t> table_;
  std::int64_t offset_ = 0;
  std::map<std::int64_t, std::int64_t> map_;
  std::int64_t run_value_ = 0, run_count_ = 0;
};

template <typename T>
std::int64_t as_label(const fs::path& path, T stored) {
  if constexpr (std::is_floating_point_v<T>) {
    // Why 2^53: beyond it a double no longer holds every whole number.
    if (!std::isfinite(stored) || stored != std::round(stored) || std::abs(stored) > 9.0e15)
      throw InputError(fmt::format("{}: a voxel holds {}; expected whole-number labels (a label "
                                   "volume resampled with interpolation?)",
                                   describe(path), static_cast<double>(stored)));
    return static_cast<std::int64_t>(stored);
  } else if constexpr (std::is_same_v<T, std::uint64_t>) {
    if (stored > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      throw InputError(fmt::format("{}: a voxel holds {}; expected a label below 2^63",
                                   describe(path), stored));
    return static_cast<std::int64_t>(stored);
  } else {
    return static_cast<std::int64_t>(stored);
  }
}

template <typename T>
Classified classify_as(const fs::path& path, const RawLabelFile& raw, const LabelMapping& m) {
  Classified out;
  out.labels.geometry = raw.geometry;
  const auto voxels = static_cast<std::size_t>(raw.geometry.voxel_count());
  const auto layers = static_cast<std::size_t>(raw.components);
  out.labels.data.assign(voxels, label_background);
  std::int64_t lowest = 0, highest = std::numeric_limits<std::int64_t>::max();
  if constexpr (std::is_integral_v<T> && sizeof(T) <= 2) {
    lowest = std::numeric_limits<T>::min();
    highest = std::numeric_limits<T>::max();
  }
  std::vector<ValueCounter> counters(layers, ValueCounter(lowest, highest));
  const unsigned char* bytes = raw.bytes.data();
  const auto femur_layer = static_cast<std::size_t>(m.femur.layer);
  const auto pelvis_layer = static_cast<std::size_t>(m.pelvis.layer);
  for (std::size_t v = 0; v < voxels; ++v) {
    bool femur = false, pelvis = false;
    for (std::size_t l = 0; l < layers; ++l) {
      T stored;
      std::memcpy(&stored, bytes + (v * layers + l) * sizeof(T), sizeof(T));
      const std::int64_t value = as_label(path, stored);
      counters[l].add(value);
      femur = femur || (l == femur_layer && value == m.femur.value);
      pelvis = pelvis || (l == pelvis_layer && value == m.pelvis.value);
    }
    if (femur) {
      out.labels.data[v] = label_femur;
      ++out.femur_voxels;
      out.overlap_voxels += pelvis;
    } else if (pelvis) {
      out.labels.data[v] = label_pelvis;
      ++out.pelvis_voxels;
    }
  }
  for (auto& c : counters) out.values.push_back(c.counts());
  for (std::size_t l = 0; l < out.values.size(); ++l)
    if (out.values[l].size() > k_max_distinct_labels)
      throw InputError(fmt::format(
          "{}: {} holds {} distinct values; expected a label volume (at most {} labels): is it an "
          "intensity image, the CT itself?",
          describe(path), layers > 1 ? fmt::format("layer {}", l) : std::string("the volume"),
          out.values[l].size(), k_max_distinct_labels));
  return out;
}

}  // namespace

Classified classify(const fs::path& path, const RawLabelFile& raw, const LabelMapping& m) {
  switch (raw.type) {
    case ComponentType::u8: return classify_as<std::uint8_t>(path, raw, m);
    case ComponentType::i8: return classify_as<std::int8_t>(path, raw, m);
    case ComponentType::u16: return classify_as<std::uint16_t>(path, raw, m);
    case ComponentType::i16: return classify_as<std::int16_t>(path, raw, m);
    case ComponentType::u32: return classify_as<std::uint32_t>(path, raw, m);
    case ComponentType::i32: return classify_as<std::int32_t>(path, raw, m);
    case ComponentType::u64: return classify_as<std::uint64_t>(path, raw, m);
    case ComponentType::i64: return classify_as<std::int64_t>(path, raw, m);
    case ComponentType::f32: return classify_as<float>(path, raw, m);
    case ComponentType::f64: return classify_as<double>(path, raw, m);
  }
  throw InputError(describe(path) + ": unknown voxel type");
}

}  // namespace coxa::labelfile
