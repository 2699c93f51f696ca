// Reading one JSON object of a spec (tables/reader.h: every problem collected
// with its JSON path, unknown keys included), and what only a spec has.
#pragma once
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "scatter/scatter.h"
#include "tables/reader.h"

namespace worldsmith::pipeline::spec_reader {

using nlohmann::json;
using tables::compact;
using tables::Ctx;
using tables::describe;
using tables::fmt;
using tables::Obj;
using tables::positive;
using Interval = scatter::Interval;

// [min, max] with min <= max, each end in lo..hi (strictly above lo when lo_open); with `nulls`, a null end is
// unbounded (-1e300 / 1e300, as Interval's defaults).
inline Interval parse_interval(Obj& o, const std::string& key, Interval def, double lo, double hi, bool lo_open,
                               bool nulls) {
  const json* v = o.get(key);
  if (!v) return def;
  std::string ends = lo_open ? "numbers > " + fmt(lo) + " and <= " + fmt(hi) : "numbers in " + fmt(lo) + ".." + fmt(hi);
  if (nulls) ends += " or null (unbounded)";
  const auto end_ok = [&](const json& e) {
    if (e.is_null()) return nulls;
    if (!e.is_number()) return false;
    const double x = e.get<double>();
    return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && x <= hi;
  };
  if (!v->is_array() || v->size() != 2 || !end_ok((*v)[0]) || !end_ok((*v)[1])) {
    o.ctx().error(o.at(key), "expected [min, max] of " + ends + ", got " + compact(*v));
    return def;
  }
  const json &a = (*v)[0], &b = (*v)[1];
  const Interval r{a.is_null() ? -1e300 : a.get<double>(), b.is_null() ? 1e300 : b.get<double>()};
  if (r.min > r.max) {
    o.ctx().error(o.at(key), "expected [min, max] with min <= max, got " + compact(*v));
    return def;
  }
  return r;
}

}  // namespace worldsmith::pipeline::spec_reader
