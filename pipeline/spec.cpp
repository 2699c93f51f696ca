// Parsing and validation of the world spec. Every problem is collected with its
// JSON path; nothing is built unless the whole spec is valid.
#include "pipeline/spec.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "exporters/files.h"
#include "exporters/input_file.h"
#include "exporters/json_input.h"
#include "exporters/landscape.h"
#include "exporters/png.h"
#include "mesh/error.h"
#include "pipeline/spec_fields.h"
#include "pipeline/terrain_meshes.h"
#include "scatter/asset.h"

namespace worldsmith::pipeline {

using namespace spec_reader;

namespace {

constexpr double kInf = 1e308;
// The longest file a biotope names: its World Partition tile layer "<name>_x63_y63.png" while it is written,
// "<name>_x63_y63.png.tmp-<pid>" (pids up to 4194304): within a file system's 255 bytes.
constexpr std::size_t kMaxBiotopeName = 255 - std::char_traits<char>::length("_x63_y63.png.tmp-4194304");
// The build's own mesh QA refuses a primitive more than this across (the diagonal of its bounding box).
constexpr double kMaxWorldAcross = 1e5;
// Deeper nesting is refused before anything recurses over the document; a spec needs 8 levels.
constexpr std::size_t kMaxSpecDepth = 64;

std::array<std::uint8_t, 3> parse_color(Obj& o, const std::string& key, std::array<std::uint8_t, 3> def) {
  const json* v = o.get(key);
  if (!v) return def;
  if (v->is_string()) {
    const std::string s = v->get<std::string>();
    if (s.size() == 7 && s[0] == '#' &&
        std::all_of(s.begin() + 1, s.end(), [](char c) { return std::isxdigit((unsigned char)c) != 0; })) {
      unsigned long x = std::stoul(s.substr(1), nullptr, 16);
      return {std::uint8_t(x >> 16), std::uint8_t(x >> 8), std::uint8_t(x)};
    }
  } else if (v->is_array() && v->size() == 3 && std::all_of(v->begin(), v->end(), [](const json& c) {
               return c.is_number_unsigned() && c.get<std::uint64_t>() <= 255;
             })) {
    return {std::uint8_t((*v)[0].get<std::uint64_t>()), std::uint8_t((*v)[1].get<std::uint64_t>()),
            std::uint8_t((*v)[2].get<std::uint64_t>())};
  }
  o.ctx().expected(o.at(key), "a colour \"#rrggbb\" or [r, g, b] in 0..255", v);
  return def;
}

const std::vector<std::pair<std::string, terrain::NoiseBasis>> kBases = {
    {"perlin", terrain::NoiseBasis::perlin},           {"value", terrain::NoiseBasis::value},
    {"simplex", terrain::NoiseBasis::simplex},         {"cellular", terrain::NoiseBasis::cellular_f1},
    {"cellular_f1", terrain::NoiseBasis::cellular_f1}, {"cellular_f2_f1", terrain::NoiseBasis::cellular_f2f1}};
const std::vector<std::pair<std::string, terrain::OctaveShape>> kShapes = {
    {"none", terrain::OctaveShape::plain},
    {"turbulence", terrain::OctaveShape::turbulence},
    {"ridged", terrain::OctaveShape::ridged},
    {"billow", terrain::OctaveShape::billow}};

terrain::Warp parse_warp(Ctx& ctx, const json* j, const std::string& path, WorldSpec& w) {
  Obj o(ctx, j, path);
  terrain::Warp warp;
  warp_section().read(o, warp, w);
  return warp;
}

terrain::NoiseLayer parse_noise(Ctx& ctx, const json* j, const std::string& path, WorldSpec& w) {
  Obj o(ctx, j, path);
  terrain::NoiseLayer n;
  noise_section().read(o, n, w);
  return n;
}

void read_octave_overrides(Obj& o, terrain::NoiseLayer& n, WorldSpec& w) {
  const json* ov = o.get("octave_overrides");
  if (!ov) return;
  if (!ov->is_array()) return o.ctx().expected(o.at("octave_overrides"), "an array of objects", ov);
  for (std::size_t i = 0; i < ov->size(); ++i) {
    Obj e(o.ctx(), &(*ov)[i], o.at("octave_overrides") + "/" + std::to_string(i));
    OctaveOverrideRead x{{}, n.octaves};
    octave_override_section().read(e, x, w);
    n.octave_overrides.push_back(x.value);
  }
}

}  // namespace

namespace {
std::vector<terrain::NoiseLayer> parse_noise_stack(Ctx& ctx, const json* j, const std::string& path, WorldSpec& w);
}  // namespace

const Section<terrain::Biotope>& biotope_section() {
  using namespace fields;
  using B = terrain::Biotope;
  static const std::vector<std::pair<std::string, terrain::BaseMode>> bases = {{"add", terrain::BaseMode::add},
                                                                               {"replace", terrain::BaseMode::replace}};
  static const Section<B> section{
      "biotope",
      {
          custom<B>(
              "name", true,
              {"string", "—", "required", "non-empty, letters, digits, `_` and `-` only (`[A-Za-z0-9_-]+`), unique",
               "Identifies the biotope in layouts; names its weight layer file (`landscape/layers/<name>.png`)."},
              R"({"type": "string", "pattern": "^[A-Za-z0-9_-]+$"})",
              [](Obj& b, B& bt, WorldSpec& w) {
                Ctx& ctx = b.ctx();
                bt.name = b.string("name", "biotope" + std::to_string(w.biotopes.size()), true);
                if (!std::all_of(bt.name.begin(), bt.name.end(),
                                 [](char c) { return std::isalnum((unsigned char)c) || c == '_' || c == '-'; }))
                  ctx.expected(b.at("name"), "a name of letters, digits, '_' and '-' (it names a file)", b.get("name"));
                if (bt.name.size() > kMaxBiotopeName)
                  ctx.error(b.at("name"), "expected a name of at most " + std::to_string(kMaxBiotopeName) +
                                              " characters (it names the files <name>_x<i>_y<j>.png, "
                                              "written as <file>.tmp-<pid> first, within 255 bytes), got " +
                                              std::to_string(bt.name.size()));
                for (auto& other : w.biotopes)
                  if (other.name == bt.name)
                    ctx.error(b.at("name"), "expected a unique name, got \"" + bt.name + "\" twice");
              }),
          custom<B>("color", false,
                    {"`\"#rrggbb\"` or `[r, g, b]`", "—", "`[128, 128, 128]`",
                     "hex digits; or three JSON integers `0..255`", "Colour in previews."},
                    R"({"$ref": "#/$defs/color"})",
                    [](Obj& b, B& bt, WorldSpec&) { bt.color = parse_color(b, "color", bt.color); }),
          number<B>("base_height", &B::base_height, 0.0, -1e5, 1e5, "metres", "Added to the scaled noise."),
          number<B>("height_scale", &B::height_scale, 1.0, -1e4, 1e4, "—",
                    "Multiplies the sum of the noise layers (and so their amplitudes and cutoffs)."),
          choice<B>(
              "base", &B::base_mode, bases, terrain::BaseMode::add,
              "With a `base_heightmap`: add this biotope's height to the base heightmap, or use this biotope's height "
              "alone. No effect without a base heightmap."),
          custom<B>("noise", true,
                    {"[noise](#noise-layers) object or non-empty array of them", "—", "required", "—",
                     "The noise stack; several layers are summed."},
                    R"({"$ref": "#/$defs/noise_stack"})",
                    [](Obj& b, B& bt, WorldSpec& w) {
                      bt.noise = parse_noise_stack(b.ctx(), b.get("noise"), b.at("noise"), w);
                    }),
          custom<B>(
              "climate", false,
              {"object", "—", "—", "see below",
               "The biotope's point in climate space; required for every biotope with a `climate` layout, accepted and "
               "unused otherwise."},
              R"({"type": "object", "additionalProperties": false, "required": ["temperature_c", "moisture"],
                        "properties": {"temperature_c": {"type": "number", "minimum": -100, "maximum": 100, "description": "Degrees Celsius."},
                                       "moisture": {"type": "number", "minimum": 0, "maximum": 1, "description": "0 dry .. 1 wet."}}})",
              [](Obj& b, B& bt, WorldSpec&) {
                const json* c = b.get("climate");
                if (!c) return;
                Obj co(b.ctx(), c, b.at("climate"));
                bt.climate = terrain::ClimatePoint{co.number("temperature_c", 10.0, -100.0, 100.0, true),
                                                   co.number("moisture", 0.5, 0.0, 1.0, true)};
              }),
          custom<B>("water_level", false,
                    {"number", "metres", "none", "`-1e5..1e5`",
                     "A lake at this level: the ground below it, connected to where this biotope holds the majority "
                     "of the blend weight, is water (before the depressions' own lakes). Needs the world's `water` "
                     "section; refused if the lake would run off the world's edge."},
                    R"({"type": "number", "minimum": -100000, "maximum": 100000})",
                    [](Obj& b, B& bt, WorldSpec&) {
                      if (b.has("water_level")) bt.water_level = b.number("water_level", 0.0, -1e5, 1e5);
                    }),
          custom<B>("material", false,
                    {"[material](#erosion) object", "—", "—", "—",
                     "How the biotope's ground erodes; used when the world has an `erosion` section."},
                    R"({"$ref": "#/$defs/material"})",
                    [](Obj& b, B& bt, WorldSpec& w) {
                      if (const json* j = b.get("material"))
                        if (Obj m(b.ctx(), j, b.at("material")); m.ok()) material_section().read(m, bt.material, w);
                    }),
      }};
  return section;
}

const Section<terrain::Material>& material_section() {
  using namespace fields;
  using M = terrain::Material;
  static const Section<M> section{
      "material",
      {
          number<M>("erodibility", &M::erodibility, 1.0, 0.0, 100.0, "—",
                    "Multiplies the erosion section's `stream_power` here: hard rock below 1, soft ground above."),
          number<M>("talus_angle", &M::talus_deg, 35.0, 5.0, 85.0, "degrees",
                    "The steepest slope the ground holds; steeper ground falls until it is this steep (scree)."),
          number<M>("deposition", &M::deposition, 1.0, 0.0, 10.0, "—",
                    "Multiplies the erosion section's `deposition` here: how readily rivers drop their sediment."),
          number<M>("uplift", &M::uplift, 1.0, 0.0, 10.0, "—",
                    "Multiplies the erosion section's `uplift` and `base_uplift` here: 0 keeps a basin down, so "
                    "that it holds a lake."),
      }};
  return section;
}

// Named starting points; the section's own keys override theirs.
const std::vector<std::pair<std::string, json>>& erosion_presets() {
  static const std::vector<std::pair<std::string, json>> presets = {
      {"light_touch", {{"steps", 15}, {"stream_power", 0.005}}},
      {"carved_valleys", {{"steps", 60}, {"stream_power", 0.02}, {"deposition", 0.5}}},
      {"worn_hills", {{"steps", 40}, {"diffusion", 12.0}, {"talus_iterations", 20}}},
      {"graded_ranges",
       {{"steps", 40}, {"stream_power", 1.0}, {"diffusion", 20.0}, {"uplift", 2.0}, {"base_uplift", 0.3}}},
  };
  return presets;
}

// The presets' names, each between `open` and `close`, joined by ", ".
std::string erosion_preset_names(const std::string& open, const std::string& close) {
  std::string out;
  for (const auto& [name, values] : erosion_presets()) out += (out.empty() ? "" : ", ") + open + name + close;
  return out;
}

const Section<terrain::ErosionParams>& erosion_section() {
  using namespace fields;
  using E = terrain::ErosionParams;
  static const std::string preset_schema = R"({"enum": [)" + erosion_preset_names("\"", "\"") + "]}";
  static const Section<E> section{
      "erosion",
      {
          custom<E>(
              "preset", false,
              {"string", "—", "—", erosion_preset_names("`\"", "\"`"),
               "Starting values named for what they do (see below); keys given beside it override them."},
              preset_schema.c_str(),
              [](Obj& o, E&, WorldSpec&) {
                const json* v = o.get("preset");
                if (!v) return;
                std::vector<std::string> names;
                for (const auto& [name, values] : erosion_presets()) names.push_back(name);
                if (!v->is_string() || std::find(names.begin(), names.end(), v->get<std::string>()) == names.end())
                  o.ctx().expected(o.at("preset"),
                                   "one of " + erosion_preset_names("\"", "\"") +
                                       (v->is_string() ? did_you_mean(v->get<std::string>(), names) : std::string()),
                                   v);
              }),
          integer<E>("steps", &E::steps, 40, 0, 1000, "—",
                     "Time steps of the coarse erosion (fluvial, hillslope, talus)."),
          number<E>("cell", &E::cell, 0.0, 0.0, 1e4, "metres",
                    "Cell size of the coarse erosion grid, rounded to whole samples; 0: the world's longer side / 512, "
                    "at least 2 samples."),
          number<E>(
              "stream_power", &E::stream_power, 0.01, 0.0, 10.0, "—",
              "K dt of the stream-power law E = K A^m S per step (A in m², S rise over run): how fast rivers cut."),
          number<E>("area_exponent", &E::area_exponent, 0.5, 0.1, 1.0, "—",
                    "m of the stream-power law; with n = 1, m is the concavity of the river profiles."),
          number<E>("deposition", &E::deposition, 1.0, 0.0, 10.0, "—",
                    "G of Yuan et al. 2019: 0 carries every grain away, about 1 fills valleys into plains and fans."),
          number<E>("diffusion", &E::diffusion, 2.0, 0.0, 1e4, "m² per step", "Hillslope creep (kappa dt)."),
          integer<E>("talus_iterations", &E::talus_iterations, 10, 0, 100, "—",
                     "Talus passes per coarse step: ground steeper than its material's `talus_angle` slides down."),
          integer<E>(
              "fine_talus_iterations", &E::fine_talus_iterations, 24, 0, 1000, "—",
              "Talus passes at full resolution after the coarse steps, for the slopes the coarse grid cannot see."),
          number<E>("uplift", &E::uplift, 0.0, 0.0, 100.0, "m per step",
                    "How fast the ground rises while it erodes, at the highest blended ground and in proportion to "
                    "the height above the lowest: mountains rise, rivers grade them into ranges of valleys."),
          number<E>("base_uplift", &E::base_uplift, 0.0, 0.0, 100.0, "m per step",
                    "Uplift everywhere but the world's edge, so that low ground drains in graded valleys too."),
          number<E>("channel_area", &E::channel_area, 1e3, 0.0, 1e12, "m²",
                    "Drainage area that wears half of the detail finer than the coarse grid off a river's bed; more "
                    "drainage wears more. 0: beds keep the noise's detail."),
      }};
  return section;
}

const Section<water::WaterParams>& water_section() {
  using namespace fields;
  using P = water::WaterParams;
  static const Section<P> section{
      "water",
      {
          number<P>("lake_min_area", &P::lake_min_area, 1e4, 0.0, 1e12, "m²",
                    "A closed depression at least this large holds a lake (if deep enough); smaller ones are filled."),
          number<P>("lake_min_depth", &P::lake_min_depth, 1.0, 0.0, 1e4, "metres",
                    "A lake's depression is at least this deep below its spill level; shallower ones are filled."),
          custom<P>("sea_level", false,
                    {"number", "metres", "no sea", "`-1e5..1e5`",
                     "Ground below this height that is open to the world's edge is sea."},
                    R"({"type": "number", "minimum": -100000, "maximum": 100000})",
                    [](Obj& o, P& x, WorldSpec&) {
                      if (o.has("sea_level")) x.sea_level = o.number("sea_level", 0.0, -1e5, 1e5);
                    }),
          number<P>("river_min_area", &P::river_min_area, 1e5, 1.0, 1e12, "m²",
                    "A river starts where this much ground drains through one sample."),
          above_zero<P>("runoff", &P::runoff, 1.0, 1e3, "m³/s per km²",
                        "Bankfull discharge per km² drained, the Q of the rivers' hydraulic geometry."),
          above_zero<P>("width_coefficient", &P::width_coefficient, 4.0, 1e3, "m",
                        "a in width = a Q^b (Leopold & Maddock 1953)."),
          number<P>("width_exponent", &P::width_exponent, 0.5, 0.0, 1.0, "—", "b in width = a Q^b."),
          above_zero<P>("depth_coefficient", &P::depth_coefficient, 0.35, 1e3, "m", "c in depth = c Q^f."),
          number<P>("depth_exponent", &P::depth_exponent, 0.4, 0.0, 1.0, "—", "f in depth = c Q^f."),
          above_zero<P>("min_width", &P::min_width, 1.0, 1e3, "metres", "The narrowest a river is drawn and carved."),
          number<P>("shore_overlap", &P::shore_overlap, 0.25, 0.0, 10.0, "metres",
                    "A lake's mesh reaches this high up its shore, under the ground, so no gap shows at the water's "
                    "edge."),
      }};
  return section;
}

const Section<terrain::Blend>& blend_section() {
  using namespace fields;
  using B = terrain::Blend;
  static const std::vector<std::pair<std::string, terrain::BlendMode>> modes = {
      {"smooth", terrain::BlendMode::smooth}, {"gaussian", terrain::BlendMode::gaussian}};
  static const Section<B> section{
      "blend",
      {
          choice<B>("mode", &B::mode, modes, terrain::BlendMode::smooth, "Blending method."),
          number<B>(
              "width", &B::width, 120.0, 0.0, 1e5, "metres",
              "Smooth mode: width of the transition band across each border, centred on it. 0 gives hard borders."),
          custom<B>(
              "kernel", false,
              {"integer", "samples", "`3`", "odd, `1..31`",
               "Gaussian mode: kernel size (kernel x kernel, applied separably)."},
              R"({"type": "integer", "enum": [1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31], "default": 3})",
              [](Obj& o, B& b, WorldSpec&) {
                b.kernel = int(o.integer("kernel", 3, 1, 31));
                if (b.kernel % 2 == 0) o.ctx().expected(o.at("kernel"), "an odd kernel size", o.get("kernel"));
              }),
          custom<B>("max_border_slope", false,
                    {"number", "rise over run", "— (every border `width` wide)", "`0.01..10`",
                     "Smooth mode with a Voronoi layout: a border between two biotopes whose mean heights differ by "
                     "d is at least d / max_border_slope wide, so that high biotopes rise over foothills instead of "
                     "walls."},
                    R"({"type": "number", "minimum": 0.01, "maximum": 10})",
                    [](Obj& o, B& b, WorldSpec&) {
                      if (o.has("max_border_slope")) b.max_border_slope = o.number("max_border_slope", 0.3, 0.01, 10.0);
                    }),
          number<B>("sigma", &B::sigma, 1.0, 0.01, 100.0, "samples",
                    "Gaussian mode: standard deviation of the kernel."),
          integer<B>(
              "range", &B::range, 30, 0, 1000, "samples",
              "Gaussian mode: samples within this (Chebyshev) distance of a border between biotopes are filtered."),
          integer<B>("passes", &B::passes, 20, 0, 200, "—", "Gaussian mode: how many times the filter is applied."),
      }};
  return section;
}

const Section<terrain::Warp>& warp_section() {
  using namespace fields;
  using W = terrain::Warp;
  static const Section<W> section{
      "warp",
      {
          number<W>("amplitude", &W::amplitude, 0.0, 0.0, 1e5, "metres", "Displacement amplitude of the first octave.",
                    true),
          number<W>("frequency", &W::frequency, 0.005, 1e-7, 10.0, "cycles per metre",
                    "Frequency of the first octave."),
          integer<W>("octaves", &W::octaves, 2, 1, 8, "—", "Number of octaves."),
          number<W>("persistence", &W::persistence, 0.5, 0.0, 1.0, "—",
                    "Amplitude factor per octave (note: a narrower range than a noise layer's)."),
          number<W>("lacunarity", &W::lacunarity, 2.0, 0.1, 8.0, "—",
                    "Frequency factor per octave (note: a narrower range than a noise layer's)."),
          integer<W>("seed", &W::seed, 0, INT64_MIN, INT64_MAX, "—", "Seed of the two warp fields."),
      }};
  return section;
}

const Section<OctaveOverrideRead>& octave_override_section() {
  using namespace fields;
  using O = OctaveOverrideRead;
  static const Section<O> section{
      "octave_override",
      {
          custom<O>("octave", true,
                    {"integer", "—", "required", "`0..octaves - 1` of the layer", "0-based octave index."},
                    R"({"type": "integer", "minimum": 0, "maximum": 23})",
                    [](Obj& o, O& x, WorldSpec&) {
                      x.value.octave = int(o.integer("octave", 0, 0, std::max(0, x.octaves - 1), true));
                    }),
          custom<O>("amplitude", false,
                    {"number", "noise units", "— (computed value)", "`-1e5..1e5`",
                     "Amplitude used for this octave instead of `amplitude * persistence^k`."},
                    R"({"type": "number", "minimum": -100000, "maximum": 100000})",
                    [](Obj& o, O& x, WorldSpec&) {
                      if (o.has("amplitude")) x.value.amplitude = o.number("amplitude", 0.0, -1e5, 1e5);
                    }),
          custom<O>("frequency", false,
                    {"number", "cycles per metre", "— (computed value)", "`1e-7..10`",
                     "Frequency used for this octave instead of `frequency * lacunarity^k`."},
                    R"({"type": "number", "minimum": 1e-7, "maximum": 10})",
                    [](Obj& o, O& x, WorldSpec&) {
                      if (o.has("frequency")) x.value.frequency = o.number("frequency", 0.01, 1e-7, 10.0);
                    }),
      }};
  return section;
}

const Section<terrain::NoiseLayer>& noise_section() {
  using namespace fields;
  using N = terrain::NoiseLayer;
  static const Section<N> section{
      "noise",
      {
          choice<N>("type", &N::basis, kBases, terrain::NoiseBasis::perlin,
                    "Noise basis (below). `\"cellular\"` is the same as `\"cellular_f1\"`."),
          integer<N>("seed", &N::seed, 0, INT64_MIN, INT64_MAX, "—",
                     "Seed of the layer; each octave derives its own seed from it and its index."),
          integer<N>("octaves", &N::octaves, 1, 1, 24, "—", "Number of octaves summed."),
          number<N>("amplitude", &N::amplitude, 1.0, -1e5, 1e5, "noise units (metres at `height_scale` 1)",
                    "Amplitude of the first octave."),
          number<N>("persistence", &N::persistence, 0.5, 0.0, 4.0, "—",
                    "Amplitude factor from one octave to the next."),
          number<N>("frequency", &N::frequency, 0.01, 1e-7, 10.0, "cycles per metre", "Frequency of the first octave."),
          number<N>(
              "lacunarity", &N::lacunarity, 2.0, 0.01, 8.0, "—",
              "Frequency factor from one octave to the next. With 1.0 all octaves share one frequency and differ only "
              "by seed."),
          custom<N>("offset", false,
                    {"`[x, y]` numbers", "metres", "`[0, 0]`", "each `-1e7..1e7`",
                     "Added to the sampling position, to move the pattern."},
                    R"({"type": "array", "prefixItems": [{"type": "number", "minimum": -10000000, "maximum": 10000000},
                          {"type": "number", "minimum": -10000000, "maximum": 10000000}],
                        "minItems": 2, "maxItems": 2, "items": false, "default": [0, 0]})",
                    [](Obj& o, N& n, WorldSpec&) {
                      n.offset = o.pair("offset", {0.0, 0.0}, -1e7, 1e7);
                    }),
          choice<N>(
              "modifier", &N::modifier, kShapes, terrain::OctaveShape::plain,
              "Shape applied to each octave's value n in [-1, 1] before it is summed: none n, turbulence \\|n\\|, "
              "billow 2\\|n\\| - 1, ridged (1 - \\|n\\|)²."),
          custom<N>("cutoff", false,
                    {"number", "noise units", "—", "`-1e6..1e6`",
                     "After the octaves are summed, values below this become this: a flat floor."},
                    R"({"type": "number", "minimum": -1000000, "maximum": 1000000})",
                    [](Obj& o, N& n, WorldSpec&) {
                      if (o.has("cutoff")) n.cutoff = o.number("cutoff", 0.0, -1e6, 1e6);
                    }),
          custom<N>("inverted_cutoff", false,
                    {"number", "noise units", "—", "`-1e6..1e6`, and `>= cutoff` when both are given",
                     "Values above this become this: a flat top."},
                    R"({"type": "number", "minimum": -1000000, "maximum": 1000000})",
                    [](Obj& o, N& n, WorldSpec&) {
                      if (o.has("inverted_cutoff")) n.inverted_cutoff = o.number("inverted_cutoff", 0.0, -1e6, 1e6);
                      if (n.cutoff && n.inverted_cutoff && *n.cutoff > *n.inverted_cutoff)
                        o.ctx().expected(o.at("inverted_cutoff"), "a number >= cutoff (" + fmt(*n.cutoff) + ")",
                                         o.get("inverted_cutoff"));
                    }),
          custom<N>("domain_warp", false,
                    {"[warp](#warps-domain_warp-and-border_warp) object", "—", "—", "—",
                     "Displaces the sampling position before the fBm (after `offset`)."},
                    R"({"$ref": "#/$defs/warp"})",
                    [](Obj& o, N& n, WorldSpec& w) {
                      if (const json* j = o.get("domain_warp"))
                        n.domain_warp = parse_warp(o.ctx(), j, o.at("domain_warp"), w);
                    }),
          custom<N>("octave_overrides", false,
                    {"array of [override](#octave_overrides) objects", "—", "`[]`", "—",
                     "Per-octave amplitude/frequency replacements."},
                    R"({"type": "array", "items": {"$ref": "#/$defs/octave_override"}})",
                    [](Obj& o, N& n, WorldSpec& w) { read_octave_overrides(o, n, w); }),
      }};
  return section;
}

namespace {

std::vector<terrain::NoiseLayer> parse_noise_stack(Ctx& ctx, const json* j, const std::string& path, WorldSpec& w) {
  std::vector<terrain::NoiseLayer> stack;
  if (!j) {
    ctx.expected(path, "a noise object or an array of them", nullptr);
  } else if (j->is_array()) {
    if (j->empty()) ctx.expected(path, "at least one noise layer", j);
    for (std::size_t i = 0; i < j->size(); ++i)
      stack.push_back(parse_noise(ctx, &(*j)[i], path + "/" + std::to_string(i), w));
  } else {
    stack.push_back(parse_noise(ctx, j, path, w));
  }
  return stack;
}

// A file named in the spec: relative paths are relative to the spec's folder.
std::filesystem::path resolve(const Ctx& ctx, const std::string& file) {
  namespace fs = std::filesystem;
  if (fs::path(file).is_absolute() || ctx.base_dir.empty() || ctx.base_dir == ".") return fs::path(file);
  return fs::path(ctx.base_dir) / file;
}

// A file named in the spec: it must exist and be a regular file (exporters/input_file.h). False after an
// error naming the field.
bool regular_input_file(Ctx& ctx, const std::string& path, const std::filesystem::path& p) {
  std::error_code ec;
  if (!std::filesystem::exists(p, ec)) {
    ctx.error(path, p.string() + ": cannot open for reading (no such file)");
    return false;
  }
  const std::string kind = exporters::irregular_file(p.string());
  if (!kind.empty()) ctx.error(path, p.string() + ": expected a regular file, got " + kind);
  return kind.empty();
}

// mask8: layout masks (8-bit grayscale or palette indices, as they are); height16: base heightmaps;
// gray: density masks, 8- or 16-bit grayscale scaled to 0..65535.
enum class RasterFormat { mask8, height16, gray };

// Images named in the spec are decoded whole at validation; larger headers are refused before a row is read.
constexpr std::int64_t kMaxImagePixels = std::int64_t(1) << 28;  // 16384 x 16384, 512 MiB as 16-bit values

void check_image_size(const std::string& file, int width, int height) {
  if (std::int64_t(width) * height > kMaxImagePixels)
    throw InputError(file + ": expected an image of at most " + std::to_string(kMaxImagePixels) +
                     " pixels (16384 x 16384), got " + std::to_string(width) + " x " + std::to_string(height));
}

mesh::Image16 read_raster(Ctx& ctx, const std::string& path, const std::string& file, RasterFormat format,
                          std::string* sha) {
  const std::filesystem::path p = resolve(ctx, file);
  mesh::Image16 r;
  if (!regular_input_file(ctx, path, p)) return r;
  try {
    // Headers first: the format and the size are checked before anything the size claims is allocated.
    if (format == RasterFormat::height16) {
      exporters::Heightmap16Reader reader(p.string());
      check_image_size(p.string(), reader.width(), reader.height());
      r.values.resize(std::size_t(reader.width()) * std::size_t(reader.height()));
      for (int y = 0; y < reader.height(); ++y)
        reader.read_row(r.values.data() + std::size_t(y) * std::size_t(reader.width()));
      r.width = reader.width();
      r.height = reader.height();
    } else {
      exporters::PngRowReader reader(p.string());
      if (format == RasterFormat::mask8 && (reader.channels() != 1 || reader.bit_depth() != 8))
        throw InputError(p.string() + ": expected an 8-bit grayscale or indexed PNG, got " +
                         std::to_string(reader.bit_depth()) + "-bit with " + std::to_string(reader.channels()) +
                         " channel(s)");
      // Palette indices are not intensities, so a density mask must be true grayscale.
      const bool gray =
          reader.channels() == 1 && !reader.indexed() && (reader.bit_depth() == 8 || reader.bit_depth() == 16);
      if (format == RasterFormat::gray && !gray)
        throw InputError(p.string() + ": expected an 8- or 16-bit grayscale PNG, got " +
                         (reader.indexed() ? std::string("an indexed (palette) PNG")
                                           : std::to_string(reader.bit_depth()) + "-bit with " +
                                                 std::to_string(reader.channels()) + " channel(s)"));
      check_image_size(p.string(), reader.width(), reader.height());
      const std::size_t row = std::size_t(reader.width());
      r.values.resize(row * std::size_t(reader.height()));
      for (int y = 0; y < reader.height(); ++y) reader.read_row(r.values.data() + std::size_t(y) * row);
      if (format == RasterFormat::gray && reader.bit_depth() == 8)
        for (auto& v : r.values) v = std::uint16_t(v * 257u);
      r.width = reader.width();
      r.height = reader.height();
    }
    *sha = exporters::file_sha256_hex(p.string());
  } catch (const InputError& e) {
    ctx.error(path, e.what());
    r = mesh::Image16{};
  }
  return r;
}

int biotope_index(Ctx& ctx, const std::vector<terrain::Biotope>& biotopes, const json* v, const std::string& path) {
  std::vector<std::string> names;
  for (auto& b : biotopes) names.push_back(b.name);
  if (v && v->is_string()) {
    auto it = std::find(names.begin(), names.end(), v->get<std::string>());
    if (it != names.end()) return int(it - names.begin());
  }
  std::string hint = v && v->is_string() ? did_you_mean(v->get<std::string>(), names) : "";
  ctx.expected(path, "the name of a biotope", v);
  ctx.errors.back() += exporters::printable(hint);
  return 0;
}

terrain::NoiseLayer default_noise(std::int64_t seed, int octaves, double amplitude, double frequency) {
  terrain::NoiseLayer n;
  n.seed = seed;
  n.octaves = octaves;
  n.amplitude = amplitude;
  n.frequency = frequency;
  return n;
}

// LOD0 first: each a maximum error, {"max_error": m} or {"max_triangles": n}.
void read_lods(Obj& o, MeshesSpec& m) {
  Ctx& ctx = o.ctx();
  const json* lods = o.get("lods");
  if (!lods) return;
  if (!lods->is_array() || lods->empty() || lods->size() > 8)
    return ctx.expected(o.at("lods"),
                        "an array of 1 to 8 LODs (errors in metres, or {\"max_error\": m} / {\"max_triangles\": n})",
                        lods);
  for (std::size_t k = 0; k < lods->size(); ++k) {
    const json& l = (*lods)[k];
    const std::string lp = o.at("lods") + "/" + std::to_string(k);
    MeshLodSpec lod;
    if (l.is_number()) {
      if (!std::isfinite(l.get<double>()) || l.get<double>() < 1e-4 || l.get<double>() > 1e5)
        ctx.expected(lp, "a maximum error in metres in 0.0001..100000", &l);
      else
        lod.max_error = l.get<double>();
    } else {
      Obj lo(ctx, &l, lp);
      if (lo.ok() && lo.has("max_error") == lo.has("max_triangles"))
        ctx.error(lp, "expected exactly one of \"max_error\" (metres) and \"max_triangles\"");
      if (lo.has("max_error")) lod.max_error = lo.number("max_error", 1.0, 1e-4, 1e5);
      if (lo.has("max_triangles")) lod.max_triangles = lo.integer("max_triangles", 2, 2, 2000000000);
    }
    m.lods.push_back(lod);
  }
}

}  // namespace

const Section<ExportSpec>& landscape_section() {
  using namespace fields;
  using E = ExportSpec;
  static const Section<E> section{
      "landscape",
      {
          custom<E>("tiles", false,
                    {"`[tiles_x, tiles_y]` integers", "tiles", "— (no tiles)",
                     "each `1..64`; the tiles must cover a valid UE landscape size (below)",
                     "Also write the heightmap and layers as World Partition tiles "
                     "`landscape/tiles/heightmap_x<i>_y<j>.png` and `landscape/tiles/<biotope>_x<i>_y<j>.png`."},
                    R"({"type": "array", "prefixItems": [{"type": "integer", "minimum": 1, "maximum": 64},
                          {"type": "integer", "minimum": 1, "maximum": 64}], "minItems": 2, "maxItems": 2, "items": false})",
                    [](Obj& l, E& x, WorldSpec& w) {
                      const json* t = l.get("tiles");
                      if (!t) return;
                      if (!t->is_array() || t->size() != 2)
                        return l.ctx().expected(l.at("tiles"), "[tiles_x, tiles_y]", t);
                      std::array<int, 2> n{int(l.as_integer((*t)[0], l.at("tiles") + "/0", 1, 1, 64)),
                                           int(l.as_integer((*t)[1], l.at("tiles") + "/1", 1, 1, 64))};
                      try {
                        exporters::landscape_tiling(w.width, w.height, n, w.source + ": " + l.at("tiles"));
                        x.landscape_tiles = n;
                      } catch (const InputError& err) {
                        l.ctx().errors.push_back(err.what());
                      }
                    }),
      }};
  return section;
}

const Section<ExportSpec>& preview_section() {
  using namespace fields;
  using E = ExportSpec;
  static const Section<E> section{
      "preview",
      {
          integer<E>("max_size", &E::preview_max_size, 2048, 16, 2048, "pixels",
                     "Largest side of `preview/preview.png` and `preview/biotopes.png` (integer box downsampling)."),
      }};
  return section;
}

const Section<MeshesSpec>& meshes_section() {
  using namespace fields;
  using M = MeshesSpec;
  static const Section<M> section{
      "meshes",
      {
          custom<M>(
              "lods", false,
              {"array of 1..8", "—", "4 levels from the relief",
               "each a number (max error), `{\"max_error\": m}` or `{\"max_triangles\": n}`",
               "LOD0 first. A number or `max_error` is the largest vertical distance, in metres, between the mesh a "
               "consumer decodes and any heightfield sample; `max_triangles` is a budget, met by the smallest error "
               "that "
               "fits it. The default is `2^round(log2(relief / 1000))` m (at least 1 cm), then x4 per level: a world "
               "of "
               "500 m relief gets 0.5, 2, 8, 32 m."},
              R"({"type": "array", "minItems": 1, "maxItems": 8, "items": {"oneOf": [
                          {"type": "number", "minimum": 0.0001, "maximum": 100000},
                          {"type": "object", "properties": {"max_error": {"type": "number", "minimum": 0.0001, "maximum": 100000}},
                           "required": ["max_error"], "additionalProperties": false},
                          {"type": "object", "properties": {"max_triangles": {"type": "integer", "minimum": 2, "maximum": 2000000000}},
                           "required": ["max_triangles"], "additionalProperties": false}]}})",
              [](Obj& o, M& m, WorldSpec&) { read_lods(o, m); }),
          custom<M>("tile_quads", false,
                    {"integer", "quads", "largest multiple of a UE component <= 512", "`1..8192`",
                     "Mesh tile size. 2017 samples (components of 126 quads): 504, so 4 x 4 tiles."},
                    R"({"type": "integer", "minimum": 1, "maximum": 8192})",
                    [](Obj& o, M& m, WorldSpec&) {
                      if (o.has("tile_quads")) m.tile_quads = int(o.integer("tile_quads", 512, 1, 8192));
                    }),
          number<M>("skirt_depth", &M::skirt_depth, 0.0, 0.0, 1e4, "m",
                    "A vertical skirt this deep below every tile border, to hide gaps where neighbours are drawn at "
                    "different LODs. 0 = none."),
          boolean<M>(
              "draco", &M::draco, true,
              "KHR_draco_mesh_compression (required extension). `false`, or `worldsmith build --no-draco`, writes "
              "plain accessors of exactly what Draco decodes: the same world, another container."),
      }};
  return section;
}

namespace {

const std::vector<std::pair<std::string, RoadPlanner>> kPlanners = {
    {"manual", RoadPlanner::manual}, {"astar", RoadPlanner::astar}, {"thesis", RoadPlanner::thesis}};

// Points: at least two, inside the world by half the deck (and its verges), no two consecutive equal.
void read_road_points(Obj& o, RoadSpec& r, const WorldSpec& w) {
  Ctx& ctx = o.ctx();
  const double x0 = w.origin[0], y0 = w.origin[1];
  const double x1 = x0 + (w.width - 1) * w.spacing, y1 = y0 + (w.height - 1) * w.spacing;
  const double m = r.params.outer();
  const json* pts = o.get("points");
  if (!pts || !pts->is_array() || pts->size() < 2) {
    ctx.expected(o.at("points"), "an array of at least 2 points [x, y] in metres", pts);
  } else {
    for (std::size_t k = 0; k < pts->size(); ++k) {
      const json& q = (*pts)[k];
      const std::string pp = o.at("points") + "/" + std::to_string(k);
      if (!q.is_array() || q.size() != 2 || !q[0].is_number() || !q[1].is_number() ||
          !std::isfinite(q[0].get<double>()) || !std::isfinite(q[1].get<double>())) {
        ctx.expected(pp, "a point [x, y] in metres", &q);
        continue;
      }
      const double x = q[0].get<double>(), y = q[1].get<double>();
      if (x < x0 + m || x > x1 - m || y < y0 + m || y > y1 - m) {
        ctx.expected(pp,
                     "a point inside the world by half the road width: x in " + fmt(x0 + m) + ".." + fmt(x1 - m) +
                         ", y in " + fmt(y0 + m) + ".." + fmt(y1 - m),
                     &q);
        continue;
      }
      if (!r.points.empty() && r.points.back()[0] == x && r.points.back()[1] == y) {
        ctx.expected(pp, "a point different from the one before it", &q);
        continue;
      }
      r.points.push_back({x, y});
    }
  }
  if (r.planner == RoadPlanner::thesis && pts && pts->is_array() && pts->size() != 2)
    ctx.expected(o.at("points"), "exactly 2 points (start and end) for the thesis planner", pts);
}

}  // namespace

const Section<RoadSpec>& road_section() {
  using namespace fields;
  using R = RoadSpec;
  const auto param = [](auto member) {
    return [member](R & r) -> auto& { return r.params.*member; };
  };
  const auto planner_is = [](RoadPlanner p) {
    return std::function<bool(const R&)>([p](const R& r) { return r.planner == p; });
  };
  const auto astar = planner_is(RoadPlanner::astar), thesis = planner_is(RoadPlanner::thesis);
  static const Section<R> section{
      "road",
      {
          custom<R>("name", true,
                    {"string", "—", "required", "unique",
                     "Names the road in messages, `roads.json` and the glTF node `Road_<name>`."},
                    R"({"type": "string", "minLength": 1})",
                    [](Obj& o, R& r, WorldSpec& w) {
                      r.name = o.string("name", "road" + std::to_string(w.roads.size()), true);
                      for (auto& other : w.roads)
                        if (other.name == r.name)
                          o.ctx().error(o.at("name"), "expected a unique name, got \"" + r.name + "\" twice");
                    }),
          custom<R>("planner", false,
                    {"string", "—", "`\"manual\"`", "`\"manual\"`, `\"astar\"`, `\"thesis\"`",
                     "How the road finds its way (below)."},
                    R"({"enum": ["manual", "astar", "thesis"], "default": "manual"})",
                    [](Obj& o, R& r, WorldSpec&) { r.planner = o.choice("planner", kPlanners, RoadPlanner::manual); }),
          custom<R>("width", false, {"number", "m", "`6`", "`> 0` .. `1000`", "Width of the deck."},
                    R"({"type": "number", "exclusiveMinimum": 0, "maximum": 1000, "default": 6})",
                    [](Obj& o, R& r, WorldSpec&) {
                      r.params.width = o.number("width", 6.0, 0.0, 1e3);
                      if (o.get("width") && r.params.width <= 0.0)
                        o.ctx().expected(o.at("width"), "a width in metres > 0", o.get("width"));
                    }),
          number<R>("verge", param(&roads::RoadParams::verge), 0.0, 0.0, 20.0, "m",
                    "A shoulder strip of the road mesh either side of the deck (gravel or grass verge), part of "
                    "`roads.glb`; the "
                    "terrain's hole, and `shoulder`, start at its outer edge."),
          custom<R>(
              "points", true,
              {"array of `[x, y]`", "metres (world)", "required",
               "at least 2; each inside the world by half the width; no two consecutive equal",
               "`manual`: the control points the road passes through. `astar`: start, waypoints, end. `thesis`: "
               "exactly start and end."},
              R"({"type": "array", "minItems": 2, "items": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}})",
              [](Obj& o, R& r, WorldSpec& w) { read_road_points(o, r, w); }),
          number<R>("verge_fall", param(&roads::RoadParams::verge_fall), 0.04, 0.0, 0.5, "fraction",
                    "The verge's slope down and away from the deck edge."),
          number<R>(
              "shoulder", param(&roads::RoadParams::shoulder), 6.0, 0.0, 1e3, "m",
              "Beyond the road mesh, the carved terrain blends back into the ground over this width (cut and fill)."),
          number<R>("strength", param(&roads::RoadParams::strength), 1.0, 0.0, 1.0, "—",
                    "How far into the shoulder the blend reaches: 1 blends over the whole shoulder with a smoothstep, "
                    "0.3 over its "
                    "first 30 % (steep embankments), 0 leaves a wall at the deck edge. The deck itself always takes "
                    "the road's surface."),
          number<R>("cross_fall", param(&roads::RoadParams::cross_fall), 0.025, 0.0, 0.2, "fraction",
                    "The deck falls from its crown to each edge by this slope (2.5 % drains water)."),
          custom<R>("max_grade", false,
                    {"number", "fraction", "`0.08`", "`> 0` .. `1`",
                     "The road is never steeper than this: the profile is a moving average of the ground, then limited "
                     "step by step "
                     "forward and backward, so it cuts and fills instead of following every bump. `astar` also plans "
                     "within it."},
                    R"({"type": "number", "exclusiveMinimum": 0, "maximum": 1, "default": 0.08})",
                    [](Obj& o, R& r, WorldSpec&) {
                      r.params.max_grade = o.number("max_grade", 0.08, 0.0, 1.0);
                      if (o.get("max_grade") && r.params.max_grade <= 0.0)
                        o.ctx().expected(o.at("max_grade"), "a grade (fraction) in 0..1, > 0", o.get("max_grade"));
                    }),
          number<R>("smoothing", param(&roads::RoadParams::smoothing), 40.0, 0.0, 1e4, "m",
                    "Length of the profile's moving average."),
          number<R>("bank", param(&roads::RoadParams::bank), 0.0, 0.0, 0.15, "fraction",
                    "Superelevation in curves: the whole deck tilts towards the inside of a curve by up to this slope, "
                    "reached at "
                    "`bank_radius` and tighter (in proportion to curvature below it), run in and out over about 30 m. "
                    "It adds to "
                    "the cross fall (the inner edge falls by both, the outer by their difference). `roads.json` then "
                    "lists it per "
                    "centerline point (`superelevation`, positive: the deck falls to the left)."),
          number<R>("bank_radius", param(&roads::RoadParams::bank_radius), 60.0, 1.0, 1e5, "m",
                    "The curve radius from which the full `bank` applies."),
          number<R>("bridge_clearance", param(&roads::RoadParams::bridge_clearance), 2.0, 0.0, 100.0, "m",
                    "Where the deck would lie over water (a lake, the sea or a river within its outer half-width) "
                    "the road crosses on a bridge, its underside at least this high over the water. The bridge "
                    "reaches on until the shoulders are clear of water, the profile ramps up to it within "
                    "`max_grade`, and the terrain under it is left as it is."),
          number<R>("bridge_max_length", param(&roads::RoadParams::bridge_max_length), 300.0, 1.0, 1e4, "m",
                    "A road that would need a longer bridge is refused, naming where."),
          number<R>("bridge_thickness", param(&roads::RoadParams::bridge_thickness), 1.2, 0.2, 10.0, "m",
                    "From the bridge deck's crown to its underside."),
          number<R>("bridge_pier_spacing", param(&roads::RoadParams::bridge_pier_spacing), 30.0, 5.0, 1e4, "m",
                    "Piers stand at most this far apart (where the ground is over half a metre below the "
                    "underside); a shorter bridge is one span."),
          integer<R>("seed", &R::seed, 0, INT64_MIN, INT64_MAX, "—",
                     "`manual` tangent jitter and `thesis` random choices."),
          only(number<R>("tangent_jitter", &R::tangent_jitter, 0.0, 0.0, 1e3, "m",
                         "`manual` only: as in the thesis, randomised end tangents. The end tangents' guide points "
                         "(the neighbour "
                         "reflected through the end) move by up to this many metres, in a direction hashed from "
                         "`seed`; the road "
                         "still passes through every point. `roads.json` then lists the guides as the first and last "
                         "control points."),
               planner_is(RoadPlanner::manual)),
          only(number<R>("grade_weight", &R::grade_weight, 10.0, 0.0, 1e4, "—",
                         "`astar`: a metre at the grade limit costs 1 + this many metres (Mizdal's `d + d(1 - a)b`, "
                         "quadratic in grade)."),
               astar),
          only(number<R>("curvature_weight", &R::curvature_weight, 1.0, 0.0, 1e4, "—",
                         "`astar`: cost per radian of turn, per metre of planning cell."),
               astar),
          only(number<R>("water_penalty", &R::water_penalty, 10.0, 1.0, 1e6, "—",
                         "`astar`: cost multiplier on the metres of a bridge (where the deck would lie over water); "
                         "a bridge goes straight across."),
               astar),
          only(number<R>("bridge_cost", &R::bridge_cost, 100.0, 0.0, 1e7, "m",
                         "`astar`: metres of cost for each bridge, on top of its length's, so the road crosses water "
                         "rarely and where the crossing is short (square to a river)."),
               astar),
          only(number<R>("reuse_factor", &R::reuse_factor, 1.0, 0.01, 1.0, "—",
                         "`astar`: cost multiplier along the decks of roads planned before this one (Galin's network "
                         "reuse). Below 1 "
                         "the road is drawn to earlier roads, but only T junctions are built: a road whose deck then "
                         "runs along or "
                         "across an earlier deck is refused, so this is off by default."),
               astar),
          only(
              custom<R>(
                  "headings", false,
                  {"integer", "—", "16, then 32, 48, 80 if needed", "`16`, `32`, `48`, `80`",
                   "`astar`: the directions a move may take (Galin's neighbourhood masks). Unset, the planner tries 16 "
                   "and, "
                   "only if no road is found, the finer masks, which climb steeper ground along its contours at 2 to 5 "
                   "times the time."},
                  R"({"enum": [16, 32, 48, 80]})",
                  [](Obj& o, R& r, WorldSpec&) {
                    if (!o.has("headings")) return;
                    const auto h = o.integer("headings", 16, 16, 80);
                    if (h != 16 && h != 32 && h != 48 && h != 80)
                      o.ctx().expected(o.at("headings"), "16, 32, 48 or 80", o.get("headings"));
                    else
                      r.headings = int(h);
                  }),
              astar),
          only(custom<R>("water_level", false,
                         {"number", "m", "none", "`-1e5..1e5`", "`astar`: ground below this height is water."},
                         R"({"type": "number", "minimum": -100000, "maximum": 100000})",
                         [](Obj& o, R& r, WorldSpec&) {
                           if (o.has("water_level")) r.water_level = o.number("water_level", 0.0, -1e5, 1e5);
                         }),
               astar),
          only(
              custom<R>(
                  "avoid", false,
                  {"object `{biotope: multiplier}`", "—", "none", "multipliers `1..1e6`; names of biotopes",
                   "`astar`: cost multipliers by the biotopes' blend weights, e.g. `{\"lake\": 100}`."},
                  R"({"type": "object", "additionalProperties": {"type": "number", "minimum": 1, "maximum": 1000000}})",
                  [](Obj& o, R& r, WorldSpec& w) {
                    const json* av = o.get("avoid");
                    if (!av) return;
                    Obj a(o.ctx(), av, o.at("avoid"));
                    if (!a.ok()) return;
                    for (auto& [name, v] : av->items()) {
                      const json key = name;
                      const int b = biotope_index(o.ctx(), w.biotopes, &key, a.at(name));
                      r.avoid.push_back({b, a.number(name, 1.0, 1.0, 1e6, true)});
                    }
                  }),
              astar),
          only(number<R>("tile", &R::thesis_tile, 64.0, 1.0, 1e5, "m", "`thesis`: the tile size of its grid."), thesis),
          only(integer<R>("tries", &R::thesis_tries, 16, 1, 1000, "—",
                          "`thesis`: random candidates per neighbouring tile before it backs out."),
               thesis),
      }};
  return section;
}

namespace {

void parse_roads(Ctx& ctx, const json* j, const std::string& path, WorldSpec& w) {
  if (!j->is_array()) return ctx.expected(path, "an array of roads", j);
  if (j->size() > 256) return ctx.expected(path, "at most 256 roads", j);
  // Road and terrain meshes share their seam vertices exactly on a 1/256 m grid, which the samples must lie on.
  if (!j->empty() && std::fabs(w.spacing * 256.0 - std::round(w.spacing * 256.0)) > 1e-9)
    ctx.error("/spacing",
              "expected a multiple of 1/256 m (0.25, 0.5, 1, 2, ...) in a world with roads, whose meshes share the "
              "terrain's vertices exactly on that grid; got " +
                  fmt(w.spacing));
  for (std::size_t i = 0; i < j->size(); ++i) {
    Obj o(ctx, &(*j)[i], path + "/" + std::to_string(i));
    if (!o.ok()) continue;
    RoadSpec r;
    road_section().read(o, r, w);
    w.roads.push_back(std::move(r));
  }
}

}  // namespace

const Section<terrain::Site>& site_section() {
  using namespace fields;
  using S = terrain::Site;
  // A coordinate inside the world: east (x, axis 0) or north (y, axis 1).
  const auto coordinate = [](std::string key, int axis, std::string allowed, std::string meaning) {
    return custom<S>(key, true, {"number", "metres", "required", std::move(allowed), std::move(meaning)},
                     R"({"type": "number"})", [key, axis](Obj& e, S& site, WorldSpec& w) {
                       const double lo = w.origin[axis], n = axis == 0 ? w.width : w.height;
                       (axis == 0 ? site.x : site.y) = e.number(key, 0.0, lo, lo + (n - 1) * w.spacing, true);
                     });
  };
  static const Section<S> section{
      "site",
      {
          coordinate("x", 0, "`origin[0] .. origin[0] + (width - 1) * spacing`", "Site position, east."),
          coordinate("y", 1, "`origin[1] .. origin[1] + (height - 1) * spacing`", "Site position, north."),
          custom<S>("biotope", true, {"string", "—", "required", "a biotope `name`", "The site's biotope."},
                    R"({"type": "string", "pattern": "^[A-Za-z0-9_-]+$"})",
                    [](Obj& e, S& site, WorldSpec& w) {
                      site.biotope = biotope_index(e.ctx(), w.biotopes, e.get("biotope"), e.at("biotope"));
                    }),
      }};
  return section;
}

const Section<terrain::Layout>& layout_section() {
  using namespace fields;
  using L = terrain::Layout;
  using K = terrain::LayoutKind;
  static const std::vector<std::pair<std::string, K>> kinds = {{"random_voronoi", K::random_voronoi},
                                                               {"manual_voronoi", K::manual_voronoi},
                                                               {"tile_grid", K::tile_grid},
                                                               {"mask", K::mask},
                                                               {"climate", K::climate}};
  const auto climate = [](auto member) {
    return [member](L & l) -> auto& { return l.climate.*member; };
  };
  using C = terrain::ClimateModel;
  // A climate field: altitude or moisture, `fallback` when the spec gives none.
  const auto field_noise = [](std::string key, std::string unit, std::string fallback_doc, std::string meaning,
                              terrain::NoiseLayer C::*member, terrain::NoiseLayer fallback) {
    return for_kinds(custom<L>(key, false,
                               {"[noise](#noise-layers) object (one, not an array)", std::move(unit),
                                std::move(fallback_doc), "—", std::move(meaning)},
                               R"({"$ref": "#/$defs/noise"})",
                               [key, member, fallback](Obj& o, L& l, WorldSpec& w) {
                                 const json* n = o.get(key);
                                 l.climate.*member = n ? parse_noise(o.ctx(), n, o.at(key), w) : fallback;
                               }),
                     {"climate"});
  };
  std::vector<std::string> names;
  for (const auto& [n, k] : kinds) names.push_back(n);
  static const Section<L> section{
      "layout",
      {
          custom<L>("type", true,
                    {"string", "—", "required",
                     "`\"random_voronoi\"`, `\"manual_voronoi\"`, `\"tile_grid\"`, `\"mask\"`, `\"climate\"`",
                     "The layout kind (below)."},
                    R"({"enum": ["random_voronoi", "manual_voronoi", "tile_grid", "mask", "climate"]})",
                    [](Obj& o, L& l, WorldSpec& w) {
                      l.kind = o.choice("type", kinds, K::random_voronoi);
                      if (o.ok() && !o.has("type")) o.ctx().expected(o.at("type"), "a layout type", nullptr);
                      if (l.kind != K::climate) return;
                      for (std::size_t i = 0; i < w.biotopes.size(); ++i)
                        if (!w.biotopes[i].climate)
                          o.ctx().expected("/biotopes/" + std::to_string(i) + "/climate",
                                           "{temperature_c, moisture} with a climate layout", nullptr);
                    }),
          for_kinds(custom<L>("border_warp", false,
                              {"[warp](#warps-domain_warp-and-border_warp) object", "—", "—", "—",
                               "Warps the position used to find the Voronoi cell, so borders wander instead of being "
                               "straight. Only for `random_voronoi`, `manual_voronoi` and `tile_grid`."},
                              R"({"$ref": "#/$defs/warp"})",
                              [](Obj& o, L& l, WorldSpec& w) {
                                if (const json* bw = o.get("border_warp"))
                                  l.border_warp = parse_warp(o.ctx(), bw, o.at("border_warp"), w);
                              }),
                    {"random_voronoi", "manual_voronoi", "tile_grid"}),
          for_kinds(integer<L>("count", &L::count, 16, 1, 4096, "—", "Number of sites."), {"random_voronoi"}),
          for_kinds(integer<L>("seed", &L::seed, 0, INT64_MIN, INT64_MAX, "—",
                               "Seed of the site positions and of their biotope order."),
                    {"random_voronoi"}),
          for_kinds(custom<L>("sites", true,
                              {"array of [site](#manual_voronoi) objects", "—", "required", "non-empty",
                               "The sites; several may share a biotope."},
                              R"({"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/site"}})",
                              [](Obj& o, L& l, WorldSpec& w) {
                                const json* s = o.get("sites");
                                if (!s || !s->is_array() || s->empty())
                                  return o.ctx().expected(o.at("sites"), "a non-empty array of {x, y, biotope}", s);
                                for (std::size_t i = 0; i < s->size(); ++i) {
                                  Obj e(o.ctx(), &(*s)[i], o.at("sites") + "/" + std::to_string(i));
                                  terrain::Site site;
                                  site_section().read(e, site, w);
                                  l.sites.push_back(site);
                                }
                              }),
                    {"manual_voronoi"}),
          for_kinds(custom<L>("tiles", true,
                              {"array of arrays of strings", "—", "required",
                               "non-empty; every row non-empty and as long as the first; each entry a biotope `name`",
                               "Rows of biotope names, **north row first**, west to east."},
                              R"({"type": "array", "minItems": 1, "items": {"type": "array", "minItems": 1,
                        "items": {"type": "string", "pattern": "^[A-Za-z0-9_-]+$"}}})",
                              [](Obj& o, L& l, WorldSpec& w) {
                                const json* t = o.get("tiles");
                                if (!t || !t->is_array() || t->empty() || !(*t)[0].is_array() || (*t)[0].empty())
                                  return o.ctx().expected(
                                      o.at("tiles"), "a non-empty array of rows of biotope names (north row first)", t);
                                const double x1 = w.origin[0] + (w.width - 1) * w.spacing;
                                const double y1 = w.origin[1] + (w.height - 1) * w.spacing;
                                const std::size_t rows = t->size(), cols = (*t)[0].size();
                                for (std::size_t r = 0; r < rows; ++r) {
                                  const std::string rp = o.at("tiles") + "/" + std::to_string(r);
                                  if (!(*t)[r].is_array() || (*t)[r].size() != cols) {
                                    o.ctx().expected(rp, "a row of " + std::to_string(cols) + " biotope names",
                                                     &(*t)[r]);
                                    continue;
                                  }
                                  for (std::size_t c = 0; c < cols; ++c) {
                                    terrain::Site site;
                                    // Tile centres: the Voronoi cells of a regular lattice are exactly its tiles.
                                    site.x = w.origin[0] + (x1 - w.origin[0]) * (double(c) + 0.5) / double(cols);
                                    site.y = y1 - (y1 - w.origin[1]) * (double(r) + 0.5) / double(rows);
                                    site.biotope =
                                        biotope_index(o.ctx(), w.biotopes, &(*t)[r][c], rp + "/" + std::to_string(c));
                                    l.sites.push_back(site);
                                  }
                                }
                              }),
                    {"tile_grid"}),
          for_kinds(custom<L>("image", true,
                              {"string (path)", "—", "required",
                               "non-empty; an 8-bit grayscale or indexed (palette) PNG, relative to the spec file",
                               "The mask. It is stretched over the whole world, first row north. For an indexed PNG "
                               "the palette index is the value."},
                              R"({"type": "string", "minLength": 1})",
                              [](Obj& o, L& l, WorldSpec& w) {
                                l.mask_path = o.string("image", "", true);
                                if (l.mask_path.empty()) return;
                                std::string sha;
                                l.mask = read_raster(o.ctx(), o.at("image"), l.mask_path, RasterFormat::mask8, &sha);
                                if (!sha.empty()) w.inputs.push_back({l.mask_path, sha});
                              }),
                    {"mask"}),
          for_kinds(custom<L>("values", true,
                              {"object", "—", "required",
                               "non-empty; keys are pixel values `\"0\"`..`\"255\"`, values biotope names",
                               "Which biotope each pixel value means. Every value the image uses must be mapped."},
                              R"({"type": "object", "minProperties": 1,
                        "propertyNames": {"pattern": "^0*(25[0-5]|2[0-4][0-9]|1[0-9][0-9]|[1-9]?[0-9])$"},
                        "additionalProperties": {"type": "string", "pattern": "^[A-Za-z0-9_-]+$"}})",
                              [](Obj& o, L& l, WorldSpec& w) {
                                Ctx& ctx = o.ctx();
                                l.mask_biotope_of_value.assign(256, -1);
                                const json* vals = o.get("values");
                                if (!vals || !vals->is_object() || vals->empty()) {
                                  ctx.expected(o.at("values"),
                                               "an object mapping pixel values \"0\"..\"255\" to biotope names", vals);
                                } else {
                                  for (auto& [k, v] : vals->items()) {
                                    const std::string vp = o.at("values") + "/" + exporters::pointer_token(k);
                                    const bool digits =
                                        !k.empty() && k.size() <= 3 &&
                                        std::all_of(k.begin(), k.end(), [](char c) { return c >= '0' && c <= '9'; });
                                    const long value = digits ? std::stol(k) : -1;
                                    if (!digits || value > 255 || std::to_string(value) != k) {
                                      ctx.error(vp, "expected a pixel value key \"0\"..\"255\", got \"" + k + "\"");
                                      continue;
                                    }
                                    l.mask_biotope_of_value[std::size_t(value)] =
                                        biotope_index(ctx, w.biotopes, &v, vp);
                                  }
                                }
                                std::set<int> missing;
                                for (std::uint16_t v : l.mask.values)
                                  if (l.mask_biotope_of_value[v] < 0) missing.insert(v);
                                if (!missing.empty())
                                  ctx.error(o.at("values"), "the mask uses pixel value " +
                                                                std::to_string(*missing.begin()) +
                                                                " that is not mapped to a biotope (" +
                                                                std::to_string(missing.size()) + " unmapped value(s))");
                              }),
                    {"mask"}),
          for_kinds(number<L>("sea_level_temperature_c", climate(&C::sea_level_temperature_c), 15.0, -100.0, 100.0,
                              "°C", "Temperature at altitude 0 and y = `origin[1]`."),
                    {"climate"}),
          for_kinds(number<L>("lapse_rate_c_per_km", climate(&C::lapse_rate_c_per_km), 6.5, 0.0, 50.0, "°C per km",
                              "Cooling per kilometre of altitude (altitudes below 0 count as 0)."),
                    {"climate"}),
          for_kinds(number<L>("latitude_gradient_c_per_km", climate(&C::latitude_gradient_c_per_km), 0.0, -1000.0,
                              1000.0, "°C per km", "Cooling per kilometre northwards (+y) from `origin[1]`."),
                    {"climate"}),
          for_kinds(number<L>("temperature_span_c", climate(&C::temperature_span_c), 40.0, 0.1, 200.0, "°C",
                              "The temperature difference that counts as one unit of climate distance (moisture "
                              "0..1 is one unit)."),
                    {"climate"}),
          for_kinds(number<L>("blend_width", climate(&C::blend_width), 0.08, 0.0, 10.0, "climate units",
                              "Width of the transitions in climate space; used instead of `blend.width`. 0 gives "
                              "hard borders."),
                    {"climate"}),
          field_noise("altitude", "metres", "perlin, seed 11, 4 octaves, amplitude 400, frequency 0.0008",
                      "Altitude field used for the temperature. Ignored when there is a `base_heightmap`: then the "
                      "base heightmap is the altitude. It is not the terrain height of the biotopes.",
                      &C::altitude, default_noise(11, 4, 400.0, 0.0008)),
          field_noise("moisture", "—", "perlin, seed 12, 3 octaves, amplitude 1, frequency 0.0012",
                      "Moisture field; its value n is mapped to clamp(0.5 + 0.5 n, 0, 1).", &C::moisture,
                      default_noise(12, 3, 1.0, 0.0012)),
      },
      {{"description", "How biotopes are placed. Omitted: random_voronoi with count 16, seed 0."}},
      Section<L>::Kinds{"type", names,
                        [](const L& l) {
                          for (const auto& [n, k] : kinds)
                            if (k == l.kind) return n;
                          return std::string();
                        },
                        "layouts"}};
  return section;
}

namespace {

// One file named twice (two species sharing an asset) is one input.
void add_input(WorldSpec& w, const std::string& path, const std::string& sha) {
  for (const auto& f : w.inputs)
    if (f.path == path) return;
  w.inputs.push_back({path, sha});
}

// "builtin:<name>" or a .glb/.gltf file relative to the spec, which must be readable and is recorded in the inputs
// (whether it is valid glTF is the scatter stage's check). `written` gets the value as written; returns the
// resolved path, "" for a built-in or an absent/empty optional one.
std::string parse_asset(Obj& o, const std::string& key, bool required, WorldSpec& w, std::string& written) {
  namespace fs = std::filesystem;
  Ctx& ctx = o.ctx();
  std::vector<std::string> builtins;
  std::string names, list;
  for (const auto& n : scatter::builtin_asset_names()) {
    names += (builtins.empty() ? "" : ", ") + n;
    list += (builtins.empty() ? "\"builtin:" : ", \"builtin:") + n + "\"";
    builtins.push_back("builtin:" + n);
  }
  const std::string what = "\"builtin:<name>\" (" + names + ") or a .glb/.gltf file";
  const json* v = o.get(key);
  if (!v) {
    if (required) ctx.expected(o.at(key), what, nullptr);
    return "";
  }
  if (!v->is_string() || (required && v->get<std::string>().empty())) {
    ctx.expected(o.at(key), what, v);
    return "";
  }
  const std::string s = v->get<std::string>();
  written = s;
  if (s.empty()) return "";  // collision: the asset's own collision mesh
  if (s.rfind("builtin:", 0) == 0) {
    if (std::find(builtins.begin(), builtins.end(), s) == builtins.end()) {
      ctx.expected(o.at(key), "one of the built-in assets " + list, v);
      ctx.errors.back() += exporters::printable(did_you_mean(s, builtins));
    }
    return "";
  }
  std::string ext = fs::path(s).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".glb" && ext != ".gltf") {
    ctx.expected(o.at(key), what, v);
    ctx.errors.back() += exporters::printable(did_you_mean(s, builtins));  // "bultin:tree"
    return "";
  }
  const fs::path p = resolve(ctx, s);
  if (!regular_input_file(ctx, o.at(key), p)) return p.string();
  try {
    add_input(w, s, exporters::file_sha256_hex(p.string()));
  } catch (const InputError& e) {
    ctx.error(o.at(key), e.what());
  }
  return p.string();
}

// Biotopes: names (factor 1 each) or {name: factor}; stored in the order of /biotopes, however they were written.
void read_species_biotopes(Obj& e, SpeciesSpec& x, WorldSpec& w) {
  Ctx& ctx = e.ctx();
  const json* b = e.get("biotopes");
  const std::string bp = e.at("biotopes");
  if (!b || !(b->is_array() || b->is_object()) || b->empty())
    return ctx.expected(bp, "a non-empty array of biotope names or an object {biotope: factor in 0..1}", b);
  if (w.biotopes.empty()) return;  // /biotopes is already reported and every name would be too
  const auto add = [&](const json& name, const std::string& np, double factor) {
    const std::size_t before = ctx.errors.size();
    const int k = biotope_index(ctx, w.biotopes, &name, np);
    if (ctx.errors.size() != before) return;
    for (const auto& [i, f] : x.biotopes)
      if (i == k) return ctx.error(np, "expected each biotope once, got \"" + name.get<std::string>() + "\" twice");
    x.biotopes.push_back({k, factor});
  };
  if (b->is_array()) {
    for (std::size_t i = 0; i < b->size(); ++i) add((*b)[i], bp + "/" + std::to_string(i), 1.0);
  } else {
    for (const auto& [name, v] : b->items()) {
      const std::string np = bp + "/" + exporters::pointer_token(name);
      if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0.0 || v.get<double>() > 1.0) {
        ctx.expected(np, "a density factor in 0..1", &v);
        continue;
      }
      add(json(name), np, v.get<double>());
    }
  }
  std::sort(x.biotopes.begin(), x.biotopes.end());
}

}  // namespace

const Section<terrain::BaseHeightmap>& base_heightmap_section() {
  using namespace fields;
  using H = terrain::BaseHeightmap;
  static const Section<H> section{
      "base_heightmap",
      {
          custom<H>(
              "path", true,
              {"string (path)", "—", "required",
               "non-empty; a 16-bit grayscale PNG, or a square 16-bit little-endian raw file with extension `.r16`, "
               "`.R16` or `.raw`; relative to the spec file",
               "The heightmap file."},
              R"({"type": "string", "minLength": 1})",
              [](Obj& o, H& b, WorldSpec& w) {
                b.path = o.string("path", "", true);
                if (b.path.empty()) return;
                std::string sha;
                b.raster = read_raster(o.ctx(), o.at("path"), b.path, RasterFormat::height16, &sha);
                if (!sha.empty()) w.inputs.push_back({b.path, sha});
              }),
          custom<H>("range_m", true,
                    {"`[min, max]` numbers", "metres", "required", "each `-1e5..1e5`, max > min",
                     "Heights that the values 0 and 65535 stand for (linear in between)."},
                    R"({"type": "array", "prefixItems": [{"type": "number", "minimum": -100000, "maximum": 100000},
                          {"type": "number", "minimum": -100000, "maximum": 100000}], "minItems": 2, "maxItems": 2, "items": false})",
                    [](Obj& o, H& b, WorldSpec&) {
                      b.range_m = o.pair("range_m", {0.0, 1.0}, -1e5, 1e5, true);
                      if (b.range_m[1] <= b.range_m[0])
                        o.ctx().expected(o.at("range_m"), "[min, max] with max > min", o.get("range_m"));
                    }),
      }};
  return section;
}

const Section<SpeciesSpec>& species_section() {
  using namespace fields;
  using S = SpeciesSpec;
  const auto rule = [](auto m) {
    return [m](S & x) -> auto& { return x.rules.*m; };
  };
  static const Section<S> section{
      "species",
      {
          custom<S>(
              "name", true,
              {"string", "—", "required",
               "non-empty, letters, digits, `_` and `-` only (`[A-Za-z0-9_-]+`), unique among species",
               "Names the species' glTF node and its value in the CSV files."},
              R"({"type": "string", "pattern": "^[A-Za-z0-9_-]+$"})",
              [](Obj& e, S& x, WorldSpec& w) {
                x.name = e.string("name", "", true);
                const auto name_char = [](char c) { return std::isalnum((unsigned char)c) || c == '_' || c == '-'; };
                if (!x.name.empty() && !std::all_of(x.name.begin(), x.name.end(), name_char))
                  e.ctx().expected(e.at("name"),
                                   "a name of letters, digits, '_' and '-' (it names a glTF node and a CSV value)",
                                   e.get("name"));
                for (const auto& other : w.scatter.species)
                  if (!x.name.empty() && other.name == x.name)
                    e.ctx().error(e.at("name"), "expected a unique name, got \"" + x.name + "\" twice");
              }),
          custom<S>("asset", true,
                    {"string", "—", "required",
                     "`\"builtin:tree\"`, `\"builtin:rock\"`, `\"builtin:bush\"`, `\"builtin:grass\"`, or a `.glb` / "
                     "`.gltf` file "
                     "(extension in any case) relative to the spec file",
                     "What each instance shows. A file must exist and be readable; its SHA-256 is recorded in the "
                     "build manifest. "
                     "Whether it is valid glTF is checked by the scatter stage, not by `validate`."},
                    R"({"type": "string", "minLength": 1, "anyOf": [
                          {"enum": ["builtin:tree", "builtin:rock", "builtin:bush", "builtin:grass"]},
                          {"pattern": "^(?!builtin:).*\\.[Gg][Ll]([Bb]|[Tt][Ff])$"}]})",
                    [](Obj& e, S& x, WorldSpec& w) { x.asset_path = parse_asset(e, "asset", true, w, x.asset); }),
          custom<S>(
              "collision", false,
              {"string", "—", "`\"\"`", "as `asset`, or `\"\"`",
               "The mesh used for the collision tests; `\"\"` or absent: the asset's own collision mesh. In a file, "
               "nodes "
               "named as UE names collision meshes (`UCX_`, `UBX_`, `USP_`, `UCP_` prefixes) are the collision mesh "
               "and "
               "are not drawn; a file without them collides with what it draws. The built-in tree collides with its "
               "trunk only, so crowns may overlap."},
              R"({"type": "string", "default": "", "anyOf": [{"const": ""},
                          {"enum": ["builtin:tree", "builtin:rock", "builtin:bush", "builtin:grass"]},
                          {"pattern": "^(?!builtin:).*\\.[Gg][Ll]([Bb]|[Tt][Ff])$"}]})",
              [](Obj& e, S& x, WorldSpec& w) {
                x.collision_path = parse_asset(e, "collision", false, w, x.collision);
              }),
          custom<S>(
              "biotopes", true,
              {"array of names, or object `{name: factor}`", "—", "required",
               "non-empty; names of biotopes, each once; factors `0..1`",
               "Where the species grows. An array means factor 1 for each. The local density is multiplied by the sum, "
               "over these biotopes, of the biotope's blend weight times its factor, so a species thins out across a "
               "border into a biotope it does not list."},
              R"({"oneOf": [
                          {"type": "array", "minItems": 1, "uniqueItems": true, "items": {"type": "string", "pattern": "^[A-Za-z0-9_-]+$"}},
                          {"type": "object", "minProperties": 1, "propertyNames": {"pattern": "^[A-Za-z0-9_-]+$"},
                           "additionalProperties": {"type": "number", "minimum": 0, "maximum": 1}}]})",
              [](Obj& e, S& x, WorldSpec& w) { read_species_biotopes(e, x, w); }),
          custom<S>(
              "density", false,
              {"number", "instances per hectare", "—", "`0..1e6`",
               "Instances per hectare where the biotope factor, the noise factor and the mask are all 1 (before the "
               "rules "
               "refuse some). 0 turns the species off. More than 4 per spacing² is clipped there (a Poisson-disk set "
               "holds at most about 0.7 per spacing²: ask for more to pack it tight)."},
              R"({"type": "number", "minimum": 0, "maximum": 1000000})",
              [](Obj& e, S& x, WorldSpec&) { x.density = e.number("density", 0.0, 0.0, 1e6); }),
          custom<S>(
              "count", false,
              {"integer", "instances", "—", "`0..1e9`",
               "Instead of `density`: this many instances in the whole world (fewer if the rules refuse). Exactly one "
               "of `density` and `count` must be given."},
              R"({"type": "integer", "minimum": 0, "maximum": 1000000000})",
              [](Obj& e, S& x, WorldSpec&) {
                const bool has_density = e.has("density"), has_count = e.has("count");
                if (has_count) x.count = e.integer("count", 0, 0, 1000000000);
                if (has_density == has_count)
                  e.ctx().error(e.path(), std::string("expected \"density\" (instances per hectare) or \"count\" "
                                                      "(instances in the world), ") +
                                              (has_density ? "not both" : "got neither"));
              }),
          custom<S>("density_noise", false,
                    {"[noise](#noise-layers) object (one, not an array)", "—", "—", "as a noise layer",
                     "Varies the density: the factor is `clamp(0.5 + noise(x, y), 0, 1)`, so an amplitude of about 0.5 "
                     "gives patches from bare to full."},
                    R"({"$ref": "#/$defs/noise"})",
                    [](Obj& e, S& x, WorldSpec& w) {
                      if (const json* n = e.get("density_noise"))
                        x.density_noise = parse_noise(e.ctx(), n, e.at("density_noise"), w);
                    }),
          custom<S>(
              "density_mask", false,
              {"string (path)", "—", "—", "an 8- or 16-bit grayscale PNG (not indexed), relative to the spec file",
               "Multiplies the density by its value (0 black .. 1 white; 8-bit values are scaled to 0..65535). "
               "Stretched over the whole world, first row north, like a layout mask. Decoded at validation; its "
               "SHA-256 is recorded in the manifest."},
              R"({"type": "string", "minLength": 1})",
              [](Obj& e, S& x, WorldSpec& w) {
                if (!e.has("density_mask")) return;
                x.density_mask = e.string("density_mask", "");
                if (x.density_mask.empty()) return;
                x.density_mask_path = resolve(e.ctx(), x.density_mask).string();
                std::string sha;
                x.density_mask_raster =
                    read_raster(e.ctx(), e.at("density_mask"), x.density_mask, RasterFormat::gray, &sha);
                if (!sha.empty()) add_input(w, x.density_mask, sha);
              }),
          above_zero<S>("spacing", rule(&scatter::SpeciesRules::spacing), 1.0, 1e4, "m",
                        "Smallest distance between two instances of this species."),
          number<S>(
              "spacing_others", rule(&scatter::SpeciesRules::spacing_others), 0.0, 0.0, 1e4, "m",
              "Smallest distance from instances of species placed before this one; between two species the larger "
              "of their two values holds."),
          interval<S>("slope", rule(&scatter::SpeciesRules::slope_deg), {0.0, 90.0}, 0.0, 90.0, false, false, "degrees",
                      "Slope of the ground an instance stands on."),
          interval<S>("altitude", rule(&scatter::SpeciesRules::altitude), {}, -1e6, 1e6, false, true, "m",
                      "Height of the ground."),
          interval<S>("relative_height", rule(&scatter::SpeciesRules::relative_height), {}, -1e6, 1e6, false, true, "m",
                      "Height above the mean ground height within `relative_radius` (positive on ridges and knolls, "
                      "negative in hollows and valleys)."),
          above_zero<S>("relative_radius", rule(&scatter::SpeciesRules::relative_radius), 50.0, 1e4, "m",
                        "Radius of that mean."),
          interval<S>(
              "road_distance", rule(&scatter::SpeciesRules::road_distance), {0.0, 1e300}, -1e6, 1e6, false, true, "m",
              "Distance from the nearest edge of a road mesh as shipped (the deck, or its verges when it has them), "
              "negative on a road. The default keeps instances off the roads; each instance's collision mesh is also "
              "tested against the road meshes. No effect in a world without roads."),
          interval<S>("water_distance", &S::water_distance, {}, 0.0, 1e6, false, true, "m",
                      "Distance from the nearest water sample (lake, river or sea), to within a sample: e.g. `[0, 15]` "
                      "for riparian species. No instance ever stands in water or within a sample of it. No effect in a "
                      "world without `water`."),
          integer<S>("priority", rule(&scatter::SpeciesRules::priority), 0, -1000000, 1000000, "—",
                     "Species with a higher priority are placed first; equal priorities in `species` order."),
          number<S>(
              "priority_radius", rule(&scatter::SpeciesRules::priority_radius), 0.0, 0.0, 1e4, "m",
              "Around each instance of this species, species placed after it (lower priority, or equal priority later "
              "in `species`) may not be placed within this distance."),
          interval<S>("yaw", rule(&scatter::SpeciesRules::yaw_deg), {0.0, 360.0}, -720.0, 720.0, false, false,
                      "degrees", "Random rotation about the vertical, uniform in the interval."),
          number<S>("align", rule(&scatter::SpeciesRules::align), 0.0, 0.0, 1.0, "—",
                    "0 stands upright; 1 along the ground's normal; in between, that fraction of the way."),
          interval<S>("scale", rule(&scatter::SpeciesRules::scale), {1.0, 1.0}, 0.0, 1e3, true, false, "—",
                      "Random uniform scale, in the interval."),
          integer<S>(
              "seed", &S::seed, 0, INT64_MIN, INT64_MAX, "—",
              "Seed of the candidate positions, rotations and scales, together with the species' `name` (so species "
              "that share a seed do not share positions). Changing one species' seed or name never moves another "
              "species' candidates."),
          boolean<S>(
              "collide", rule(&scatter::SpeciesRules::collide), true,
              "Test each instance's collision mesh exactly against other instances and the road meshes: refused when "
              "any of its triangles crosses one of theirs (found by casting every edge of each mesh at the other with "
              "Embree), or when one closed mesh holds the other whole; `false`: spacing only."),
      },
      {{"oneOf",
        {{{"required", {"density"}}, {"properties", {{"density", true}}}, {"type", "object"}},
         {{"required", {"count"}}, {"properties", {{"count", true}}}, {"type", "object"}}}}}};
  return section;
}

namespace {

void parse_scatter(Ctx& ctx, const json* j, const std::string& path, WorldSpec& w) {
  Obj o(ctx, j, path);
  scatter_section().read(o, w.scatter, w);
}

void read_species_list(Obj& o, WorldSpec& w) {
  Ctx& ctx = o.ctx();
  const json* list = o.get("species");
  if (!list) return;
  if (!list->is_array()) return ctx.expected(o.at("species"), "an array of species", list);
  if (list->size() > 256) return ctx.expected(o.at("species"), "at most 256 species", list);
  for (std::size_t i = 0; i < list->size(); ++i) {
    Obj e(ctx, &(*list)[i], o.at("species") + "/" + std::to_string(i));
    if (!e.ok()) continue;
    SpeciesSpec x;
    species_section().read(e, x, w);
    w.scatter.species.push_back(std::move(x));
  }
}

}  // namespace

const Section<ScatterSpec>& scatter_section() {
  using namespace fields;
  using S = ScatterSpec;
  static const Section<S> section{
      "scatter",
      {
          boolean<S>(
              "write_rejected", &S::write_rejected, false,
              "Also write `scatter/rejected.csv` (every refused candidate and why) and `preview/rejected.png` (them "
              "on the map, coloured by reason: slope orange, altitude purple, relative height cyan, road red, "
              "spacing yellow, priority magenta, collision white, count grey)."),
          custom<S>("species", false,
                    {"array of species objects", "—", "`[]`", "`0..256` entries",
                     "The species, in order (ties of `priority` place in this order)."},
                    R"({"type": "array", "maxItems": 256, "items": {"$ref": "#/$defs/species"}, "default": []})",
                    [](Obj& o, S&, WorldSpec& w) { read_species_list(o, w); }),
      }};
  return section;
}

namespace {

// Heights a noise layer can reach: every octave at most its amplitude either way.
double noise_reach(const terrain::NoiseLayer& n) {
  double reach = 0.0, amplitude = std::fabs(n.amplitude);
  for (int k = 0; k < n.octaves; ++k, amplitude *= n.persistence) {
    double a = amplitude;
    for (const auto& o : n.octave_overrides)
      if (o.octave == k && o.amplitude) a = std::fabs(*o.amplitude);
    reach += a;
  }
  return reach;
}

// The build's mesh QA refuses a mesh more than kMaxWorldAcross across, heights included: a world that
// could exceed it is refused here, by its field. Heights are bounded by the noise stacks' sums of
// octave amplitudes, which fBm seldom reaches, so this errs on the side of refusing.
void check_world_extent(Ctx& ctx, const WorldSpec& w) {
  const double across = std::hypot((w.width - 1) * w.spacing, (w.height - 1) * w.spacing);
  if (across > kMaxWorldAcross)
    return ctx.error("/spacing", "expected a world at most " + fmt(kMaxWorldAcross) +
                                     " m across (the diagonal; the build's mesh QA "
                                     "refuses larger meshes), got " +
                                     std::to_string(w.width) + " x " + std::to_string(w.height) + " samples " +
                                     fmt(w.spacing) + " m apart: " + fmt(across) + " m");
  double hi = -kInf, lo = kInf;
  std::size_t widest = 0;
  double widest_reach = -1.0;
  for (std::size_t i = 0; i < w.biotopes.size(); ++i) {
    const auto& b = w.biotopes[i];
    double reach = 0.0;
    for (const auto& n : b.noise) reach += noise_reach(n);
    reach *= std::fabs(b.height_scale);
    if (reach > widest_reach) widest = i, widest_reach = reach;
    hi = std::max(hi, b.base_height + reach), lo = std::min(lo, b.base_height - reach);
  }
  if (w.biotopes.empty()) return;
  if (w.base_heightmap)
    hi += std::max(0.0, w.base_heightmap->range_m[1]), lo += std::min(0.0, w.base_heightmap->range_m[0]);
  const double relief = hi - lo;
  if (!(std::hypot(across, relief) <= kMaxWorldAcross))
    ctx.error("/biotopes/" + std::to_string(widest) + "/noise",
              "expected heights within " + fmt(kMaxWorldAcross) +
                  " m across with the world (the diagonal; the build's mesh QA refuses larger meshes) "
                  "(the sum of every octave's amplitude, times height_scale, either way from base_height), got up to " +
                  fmt(relief) + " m (" + fmt(widest_reach) + " m either way from this biotope)");
}

// A size must be a UE landscape size and fit in memory: refused before anything is allocated.
void check_size(Obj& o, const WorldSpec& w) {
  Ctx& ctx = o.ctx();
  if (!exporters::landscape_layout(w.width, w.height)) {
    std::string hint;
    for (int side : std::set<int>{w.width, w.height}) {
      if (exporters::landscape_layout(side, side)) continue;
      std::string near;
      for (int n : exporters::nearest_landscape_sizes(side)) near += (near.empty() ? "" : " or ") + std::to_string(n);
      hint += "; nearest valid to " + std::to_string(side) + ": " + near;
    }
    if (hint.empty()) hint = "; each side is valid alone, but not with the same quads per section and sections";
    const std::string got =
        w.width == w.height ? std::to_string(w.width) : std::to_string(w.width) + " x " + std::to_string(w.height);
    ctx.error(o.at("size"),
              "expected a valid UE landscape size ((N - 1) divisible by quads per section x sections per "
              "component, the same for both sides), got " +
                  got + hint);
  }
  const double samples = double(w.width) * double(w.height);
  const double phys = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
  const json* biotopes = o.get("biotopes");
  const double per_sample = 4.0 /*heights*/ + 2.0 /*16-bit export*/ + 8.0 /*preview, worst case*/ +
                            double(biotopes && biotopes->is_array() ? biotopes->size() : 1) /*8-bit layers*/;
  if (samples * per_sample > 0.8 * phys) {
    std::ostringstream m;
    m.precision(3);
    m << "expected a size that fits in memory, got " << w.width << " x " << w.height << " samples, which need about "
      << samples * per_sample / 1e9 << " GB; this machine has " << phys / 1e9 << " GB";
    ctx.error(o.at("size"), m.str());
  }
}

// A mesh budget the tiling cannot meet, an error Draco's grid cannot hold, tiles narrower than the roads:
// said now, not halfway through the build. `e` is the export object.
void check_meshes(Obj& e, const WorldSpec& w) {
  Ctx& ctx = e.ctx();
  // A budget below two triangles per tile cannot be met.
  const auto layout = exporters::landscape_layout(w.width, w.height);
  const int quads = w.exports.meshes.tile_quads.value_or(
      layout ? default_tile_quads(layout->quads_per_section * layout->sections_per_component) : 512);
  const auto tiling = mesh::mesh_tiling(w.width, w.height, quads);
  const std::int64_t tiles = std::int64_t(tiling.nx) * tiling.ny;
  // More than the full-resolution mesh asks for an error of 0, which no position grid meets.
  const std::int64_t full = 2 * std::int64_t(w.width - 1) * (w.height - 1);
  // Draco's position grid is max_error / 64 (rounded down to a power of 2); coarser than the smallest tile,
  // that tile's vertices collapse onto one another.
  const int last_x = (w.width - 1) - (tiling.nx - 1) * quads, last_y = (w.height - 1) - (tiling.ny - 1) * quads;
  const double smallest_tile_m = std::min({quads, last_x, last_y}) * w.spacing;
  for (std::size_t k = 0; k < w.exports.meshes.lods.size(); ++k) {
    const std::string lp = e.at("meshes") + "/lods/" + std::to_string(k);
    const auto& lod = w.exports.meshes.lods[k];
    if (const auto n = lod.max_triangles; n && *n < 2 * tiles)
      ctx.error(lp + "/max_triangles", "expected at least " + std::to_string(2 * tiles) + " (2 per tile, " +
                                           std::to_string(tiles) + " tiles), got " + std::to_string(*n));
    else if (n && *n > full)
      ctx.error(lp + "/max_triangles", "expected at most " + std::to_string(full) +
                                           " (the full-resolution mesh, 2 per quad), got " + std::to_string(*n));
    if (const auto m = lod.max_error; m && *m > 64.0 * smallest_tile_m)
      ctx.error(lp + (e.get("meshes")->at("lods")[k].is_object() ? "/max_error" : ""),
                "expected at most " + fmt(64.0 * smallest_tile_m) + " m (64 x the smallest mesh tile, " +
                    fmt(smallest_tile_m) + " m: Draco's position grid is 1/64 of the error), got " + fmt(*m));
  }
  // A tile no wider than a deck can lie wholly under it and have no surface to write
  // (measured: width 4 m, 4 quads fail, 5 build); twice the widest deck keeps junctions clear.
  double widest = 0.0;
  for (const auto& r : w.roads) widest = std::max(widest, 2.0 * r.params.outer());
  if (const auto q = w.exports.meshes.tile_quads; q && !w.roads.empty() && double(*q) * w.spacing < 2.0 * widest)
    ctx.error(e.at("meshes") + "/tile_quads",
              "expected tiles at least " + fmt(2.0 * widest) + " m across (twice the widest road deck, " + fmt(widest) +
                  " m) in a world with roads, got " + std::to_string(*q) + " quads of " + fmt(w.spacing) + " m");
}

// An object-valued key read through its section's table; an absent key keeps the defaults.
template <class T>
void read_object(Obj& o, const std::string& key, const Section<T>& section, T& x, WorldSpec& w) {
  if (const json* j = o.get(key))
    if (Obj sub(o.ctx(), j, o.at(key)); sub.ok()) section.read(sub, x, w);
}

}  // namespace

const Section<ExportSpec>& export_section() {
  using namespace fields;
  using E = ExportSpec;
  static const Section<E> section{
      "export",
      {
          custom<E>("landscape", false,
                    {"[landscape](#exportlandscape) object", "—", "—", "keys below", "UE landscape export options."},
                    R"({"$ref": "#/$defs/landscape"})",
                    [](Obj& o, E& x, WorldSpec& w) { read_object(o, "landscape", landscape_section(), x, w); }),
          custom<E>("preview", false,
                    {"[preview](#exportpreview) object", "—", "—", "keys below", "Preview image options."},
                    R"({"$ref": "#/$defs/preview"})",
                    [](Obj& o, E& x, WorldSpec& w) { read_object(o, "preview", preview_section(), x, w); }),
          custom<E>("meshes", false,
                    {"[meshes](#exportmeshes) object", "—", "—", "keys below",
                     "Terrain LOD meshes `meshes/terrain_lod<K>.glb`."},
                    R"({"$ref": "#/$defs/meshes"})",
                    [](Obj& o, E& x, WorldSpec& w) {
                      if (!o.has("meshes")) return;
                      read_object(o, "meshes", meshes_section(), x.meshes, w);
                      check_meshes(o, w);
                    }),
          choice<E>("viewer", &E::viewer,
                    std::vector<std::pair<std::string, ViewerExport>>{{"full", ViewerExport::full},
                                                                      {"without_masks", ViewerExport::without_masks},
                                                                      {"none", ViewerExport::none}},
                    ViewerExport::full,
                    "The offline viewer `viewer/index.html`: `full` opens everything from file://; "
                    "`without_masks` leaves out the texturing masks' copies (most of its size; their overlays then "
                    "need `worldsmith view`); `none` writes no viewer."),
      }};
  return section;
}

const Section<WorldSpec>& world_section() {
  using namespace fields;
  using W = WorldSpec;
  static const Section<W> section{
      "world",
      {
          custom<W>("name", false,
                    {"string", "—", "`\"world\"`", "non-empty", "World name, written to the build manifest."},
                    R"({"type": "string", "minLength": 1, "default": "world"})",
                    [](Obj& o, W& x, W&) { x.name = o.string("name", "world"); }),
          custom<W>("version", false, {"integer", "—", "`1`", "`1`", "Format version; only 1 exists."},
                    R"({"const": 1, "default": 1})", [](Obj& o, W&, W&) { o.integer("version", 1, 1, 1); }),
          custom<W>(
              "size", false,
              {"integer or `[width, height]`", "samples", "`2017`",
               "each side an integer `2..1048576` that is a valid UE landscape size, and the whole world must fit in "
               "memory (below)",
               "Number of samples per side; an integer N means N x N. A valid UE landscape size has (N - 1) divisible "
               "by quads per section (7, 15, 31, 63, 127, 255) x sections per component (1 or 2)."},
              R"({"default": 2017, "oneOf": [{"type": "integer", "minimum": 2, "maximum": 1048576},
                    {"type": "array", "prefixItems": [{"type": "integer", "minimum": 2, "maximum": 1048576},
                      {"type": "integer", "minimum": 2, "maximum": 1048576}], "minItems": 2, "maxItems": 2, "items": false}]})",
              [](Obj& o, W& x, W&) {
                if (const json* s = o.get("size")) {
                  if (s->is_array() && s->size() == 2) {
                    x.width = int(o.as_integer((*s)[0], o.at("size") + "/0", 2017, 2, 1 << 20));
                    x.height = int(o.as_integer((*s)[1], o.at("size") + "/1", 2017, 2, 1 << 20));
                  } else {
                    x.width = x.height = int(o.as_integer(*s, o.at("size"), 2017, 2, 1 << 20));
                  }
                }
                check_size(o, x);
              }),
          number<W>("spacing", &W::spacing, 1.0, 0.01, 1000.0, "metres",
                    "Distance between neighbouring samples (UE's landscape quad size)."),
          custom<W>("origin", false,
                    {"`[x, y]` numbers", "metres", "`[0, 0]`", "each `-1e7..1e7`",
                     "World position of the south-west sample."},
                    R"({"type": "array", "prefixItems": [{"type": "number", "minimum": -10000000, "maximum": 10000000},
                          {"type": "number", "minimum": -10000000, "maximum": 10000000}],
                        "minItems": 2, "maxItems": 2, "items": false, "default": [0, 0]})",
                    [](Obj& o, W& x, W&) {
                      x.origin = o.pair("origin", {0.0, 0.0}, -1e7, 1e7);
                    }),
          custom<W>("biotopes", true,
                    {"array of [biotope](#biotopes) objects", "—", "required", "`1..64` entries", "The terrain types."},
                    R"({"type": "array", "minItems": 1, "maxItems": 64, "items": {"$ref": "#/$defs/biotope"}})",
                    [](Obj& o, W& x, W&) {
                      const json* biotopes = o.get("biotopes");
                      if (!biotopes || !biotopes->is_array() || biotopes->empty())
                        return o.ctx().expected(o.at("biotopes"), "a non-empty array of biotopes", biotopes);
                      if (biotopes->size() > 64)
                        return o.ctx().expected(o.at("biotopes"), "at most 64 biotopes", biotopes);
                      for (std::size_t i = 0; i < biotopes->size(); ++i) {
                        Obj b(o.ctx(), &(*biotopes)[i], o.at("biotopes") + "/" + std::to_string(i));
                        terrain::Biotope bt;
                        biotope_section().read(b, bt, x);
                        x.biotopes.push_back(std::move(bt));
                      }
                    }),
          custom<W>("base_heightmap", false,
                    {"[base_heightmap](#base_heightmap) object", "—", "—", "see below",
                     "A 16-bit heightmap the biotopes are added to or replace."},
                    R"({"$ref": "#/$defs/base_heightmap"})",
                    [](Obj& o, W& x, W&) {
                      const json* base = o.get("base_heightmap");
                      if (!base) return;
                      Obj bo(o.ctx(), base, o.at("base_heightmap"));
                      terrain::BaseHeightmap b;
                      base_heightmap_section().read(bo, b, x);
                      x.base_heightmap = std::move(b);
                    }),
          custom<W>("layout", false,
                    {"[layout](#layout) object", "—", "random_voronoi, `count` 16, `seed` 0", "see below",
                     "Where each biotope is."},
                    R"({"$ref": "#/$defs/layout"})",
                    [](Obj& o, W& x, W&) {
                      const json* j = o.get("layout");
                      if (x.biotopes.empty()) return;  // /biotopes is reported, and every name would be too
                      Obj l(o.ctx(), j, o.at("layout"));
                      layout_section().read(l, x.layout, x);
                    }),
          custom<W>("blend", false,
                    {"[blend](#blend) object", "—", "smooth, width 120 m", "see below", "How biotopes meet."},
                    R"({"$ref": "#/$defs/blend"})",
                    [](Obj& o, W& x, W&) { read_object(o, "blend", blend_section(), x.blend, x); }),
          custom<W>("erosion", false,
                    {"[erosion](#erosion) object", "—", "no erosion", "see below",
                     "Rivers, hillslopes and scree shape the blended heights."},
                    R"({"$ref": "#/$defs/erosion"})",
                    [](Obj& o, W& x, W&) {
                      const json* j = o.get("erosion");
                      if (!j) return;
                      json with_preset = *j;  // the preset's values where the section gives none
                      if (j->is_object() && j->contains("preset") && (*j)["preset"].is_string())
                        for (const auto& [name, values] : erosion_presets())
                          if (name == (*j)["preset"].get<std::string>())
                            for (const auto& [k, v] : values.items())
                              if (!j->contains(k)) with_preset[k] = v;
                      if (Obj e(o.ctx(), &with_preset, o.at("erosion")); e.ok())
                        erosion_section().read(e, x.erosion.emplace(), x);
                    }),
          custom<W>("water", false,
                    {"[water](#water) object", "—", "no water", "see below",
                     "Lakes in the depressions, rivers along the drainage, an optional sea."},
                    R"({"$ref": "#/$defs/water"})",
                    [](Obj& o, W& x, W&) {
                      if (o.has("water")) read_object(o, "water", water_section(), x.water.emplace(), x);
                    }),
          custom<W>("roads", false,
                    {"array of [road](#roads) objects", "—", "none", "`0..256` entries",
                     "Roads, planned and carved in order."},
                    R"({"type": "array", "maxItems": 256, "items": {"$ref": "#/$defs/road"}})",
                    [](Obj& o, W& x, W&) {
                      if (const json* rd = o.get("roads")) parse_roads(o.ctx(), rd, o.at("roads"), x);
                    }),
          custom<W>("scatter", false,
                    {"[scatter](#scatter) object", "—", "no species", "see below",
                     "Trees, rocks and other assets placed over the terrain."},
                    R"({"$ref": "#/$defs/scatter"})",
                    [](Obj& o, W& x, W&) {
                      if (const json* sc = o.get("scatter")) parse_scatter(o.ctx(), sc, o.at("scatter"), x);
                    }),
          custom<W>(
              "export", false,
              {"[export](#export) object", "—", "—", "see below", "Landscape tiles, preview size, terrain meshes."},
              R"({"$ref": "#/$defs/export"})",
              [](Obj& o, W& x, W&) {
                if (const json* ex = o.get("export")) {
                  Obj e(o.ctx(), ex, o.at("export"));
                  export_section().read(e, x.exports, x);
                }
              }),
      },
      // A climate layout needs every biotope's climate point.
      nlohmann::ordered_json::parse(
          R"({"if": {"properties": {"layout": {"type": "object", "properties": {"type": {"const": "climate"}},
                                      "required": ["type"]}}, "required": ["layout"], "type": "object"},
                              "then": {"properties": {"biotopes": {"type": "array", "items": {"type": "object",
                                        "properties": {"climate": {"type": "object"}}, "required": ["climate"]}}}}})")};
  return section;
}

WorldSpec parse_world_spec(const std::string& text, const std::string& source, const std::string& base_dir) {
  json root;
  try {
    root = exporters::parse_json_input(text, kMaxSpecDepth);
  } catch (const exporters::JsonInputError& e) {
    const std::string at = source + ":" + std::to_string(e.line) + ":" + std::to_string(e.column) + ": ";
    if (!e.syntax) throw InputError(exporters::printable(at + (e.pointer.empty() ? "/" : e.pointer) + ": " + e.what()));
    throw InputError(
        exporters::printable(at + "invalid JSON" + (e.pointer.empty() ? "" : " at " + e.pointer) + ": " + e.what()));
  }
  Ctx ctx{source, base_dir, {}};
  WorldSpec w;
  w.source = source;
  w.base_dir = base_dir;
  {
    Obj o(ctx, &root, "");
    if (!o.ok()) throw InputError(ctx.errors.front());
    world_section().read(o, w, w);
  }
  for (std::size_t k = 0; k < w.biotopes.size(); ++k)
    if (w.biotopes[k].water_level && !w.water)
      ctx.error("/biotopes/" + std::to_string(k) + "/water_level",
                "a water level needs the world's water section (add \"water\": {})");
  check_world_extent(ctx, w);
  if (!ctx.errors.empty()) {
    std::string all;
    for (std::size_t i = 0; i < ctx.errors.size() && i < 50; ++i) all += (i ? "\n" : "") + ctx.errors[i];
    if (ctx.errors.size() > 50) all += "\n... and " + std::to_string(ctx.errors.size() - 50) + " more";
    throw InputError(all);
  }
  w.normalised_json = root.dump();
  return w;
}

WorldSpec load_world_spec(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) throw InputError(path + ": cannot open the spec for reading");
  std::stringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read the spec");
  std::string base = std::filesystem::path(path).parent_path().string();
  return parse_world_spec(buf.str(), std::filesystem::path(path).filename().string(), base.empty() ? "." : base);
}

WorldSpec default_world_spec() { return parse_world_spec(default_world_json(), "default.json", "."); }

terrain::TerrainParams terrain_params(const WorldSpec& spec) {
  return {spec.width,     spec.height,  spec.spacing, spec.origin,
          &spec.biotopes, &spec.layout, &spec.blend,  spec.base_heightmap ? &*spec.base_heightmap : nullptr};
}

terrain::ErosionParams erosion_params(const WorldSpec& spec) {
  terrain::ErosionParams p = spec.erosion.value_or(terrain::ErosionParams{});
  p.materials.clear();
  for (const auto& b : spec.biotopes) p.materials.push_back(b.material);
  return p;
}

}  // namespace worldsmith::pipeline
