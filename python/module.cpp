// The Python module `drc` (its compiled part, drc._core): numpy volumes in, images and records
// out, through the same harness functions as the CLI (load_volume, run_render_job,
// run_experiment), so a render from Python and `drc render` on the same voxels give the same ray
// image and counters.
//
// Axes: a C-contiguous array of shape (nz, ny, nx) is the raw convention (x fastest in memory) and
// is read in place, without a copy. A nibabel-style (nx, ny, nz) Fortran-ordered array becomes
// that by `.T`, also without a copy. Anything else is refused with a message saying so.
// The GIL is released during loading, the cast and the image stages; `run` polls for Ctrl-C and
// stops the sweep after the current case (the results file stays valid, a rerun resumes).
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <future>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>

#include "harness/core/kernel.hpp"
#include "harness/experiment/config.hpp"
#include "harness/experiment/render_job.hpp"
#include "harness/experiment/runner.hpp"
#include "harness/io/atomic_file.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/scenes/scene.hpp"

namespace py = pybind11;

namespace {

// ---- JSON <-> Python, by the Python json module (exact for every JSON value drc writes) ----
py::object to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}
nlohmann::json from_python(const py::handle& o) {
  return nlohmann::json::parse(py::module_::import("json").attr("dumps")(o).cast<std::string>());
}

// ---- numpy <-> Volume ----
drc::Volume volume_from_array(const py::array& a) {
  if (a.ndim() != 3) {
    throw py::value_error(fmt::format(
        "drc: a volume is a 3-D array of shape (nz, ny, nx), got {} dimension(s)", a.ndim()));
  }
  drc::DType type;
  if (a.dtype().is(py::dtype::of<std::uint8_t>())) {
    type = drc::DType::u8;
  } else if (a.dtype().is(py::dtype::of<std::uint16_t>())) {
    type = drc::DType::u16;
  } else if (a.dtype().is(py::dtype::of<float>())) {
    type = drc::DType::f32;
  } else {
    throw py::type_error(
        fmt::format("drc: voxel dtype {} is not supported; use uint8, uint16 or float32 (e.g. "
                    "a.astype(np.float32))",
                    py::str(a.dtype()).cast<std::string>()));
  }
  if (!(a.flags() & py::array::c_style)) {
    throw py::value_error(
        "drc: the volume must be C-contiguous with shape (nz, ny, nx) (x fastest); use "
        "np.ascontiguousarray(v), or v.T for a Fortran-ordered (nx, ny, nz) array");
  }
  if (!a.writeable()) {
    // Kernels only read; a read-only array is still fine to view.
  }
  const drc::Dims dims{a.shape(2), a.shape(1), a.shape(0)};
  return drc::Volume::view_of(dims, type, const_cast<void*>(a.data()), nullptr);
}

// An array that owns a copy of a loaded volume (kept alive by a capsule).
py::array array_from_volume(drc::Volume&& v) {
  auto* owned = new drc::Volume(std::move(v));
  py::capsule keep(owned, [](void* p) { delete static_cast<drc::Volume*>(p); });
  const auto& d = owned->dims();
  const std::vector<py::ssize_t> shape{d[2], d[1], d[0]};
  switch (owned->dtype()) {
    case drc::DType::u8:
      return py::array_t<std::uint8_t>(shape, owned->data<std::uint8_t>(), keep);
    case drc::DType::u16:
      return py::array_t<std::uint16_t>(shape, owned->data<std::uint16_t>(), keep);
    case drc::DType::f32:
      break;
  }
  return py::array_t<float>(shape, owned->data<float>(), keep);
}

template <class T>
py::array image(const std::vector<T>& data, std::int64_t rows, std::int64_t cols,
                int channels = 1) {
  if (data.empty()) return py::none();
  std::vector<py::ssize_t> shape{rows, cols};
  if (channels > 1) shape.push_back(channels);
  py::array_t<T> out(shape);
  std::copy(data.begin(), data.end(), out.mutable_data());
  return out;
}

// ---- keyword arguments: every name checked, values parsed by the harness's own parsers ----
class Keywords {
 public:
  Keywords(const py::kwargs& kw, std::string owner) : owner_(std::move(owner)) {
    for (const auto& item : kw) {
      values_[item.first.cast<std::string>()] = py::reinterpret_borrow<py::object>(item.second);
    }
  }
  template <class T>
  T get(const std::string& name, T fallback) {
    known_.insert(name);
    const auto it = values_.find(name);
    if (it == values_.end() || it->second.is_none()) return fallback;
    try {
      return it->second.cast<T>();
    } catch (const py::cast_error&) {
      throw py::type_error(fmt::format("{}: bad type for keyword '{}': {}", owner_, name,
                                       py::str(py::type::of(it->second)).cast<std::string>()));
    }
  }
  bool given(const std::string& name) {
    known_.insert(name);
    const auto it = values_.find(name);
    return it != values_.end() && !it->second.is_none();
  }
  void finish() const {
    for (const auto& [name, value] : values_) {
      if (!known_.count(name)) {
        throw py::type_error(fmt::format("{}: unknown keyword '{}'; known: {}", owner_, name,
                                         fmt::join(known_, ", ")));
      }
    }
  }

 private:
  std::string owner_;
  std::map<std::string, py::object> values_;
  std::set<std::string> known_;
};

drc::IVec3 ivec3(const std::vector<std::int64_t>& v, const char* what) {
  if (v.size() != 3) throw py::value_error(fmt::format("drc: {} needs 3 components", what));
  return {v[0], v[1], v[2]};
}

drc::RenderRequest render_request(const drc::Volume& volume, Keywords& kw) {
  drc::RenderRequest req;
  req.kernel = kw.given("kernel") ? &drc::find_kernel(kw.get<std::string>("kernel", ""))
                                  : &drc::default_kernel();
  drc::RenderParams& p = req.params;
  const std::string projection = kw.get<std::string>("projection", "first_hit");
  p.projection = drc::parse_projection(projection);
  p.threshold = kw.get<double>("threshold", 1.0);
  if (!std::isfinite(p.threshold)) throw py::value_error("drc: threshold must be finite");
  p.early_termination = kw.get<bool>("early_termination", true);
  drc::parse_skip(kw.get<std::string>("skip", "bbox,bricks"), p);
  p.step = kw.get<double>("step", 0.5);
  if (!(p.step > 0) || !std::isfinite(p.step)) throw py::value_error("drc: step must be > 0");
  p.refine = kw.get<bool>("refine", true);
  p.attenuation = kw.get<double>("attenuation", 0.0);
  if (!(p.attenuation >= 0) || !std::isfinite(p.attenuation))
    throw py::value_error("drc: attenuation must be finite and >= 0");
  p.opacity_threshold = kw.get<double>("opacity_threshold", 0.99);
  if (!(p.opacity_threshold > 0)) throw py::value_error("drc: opacity_threshold must be > 0");
  if (kw.given("transfer_function"))
    p.transfer = drc::parse_transfer_function(kw.get<std::string>("transfer_function", ""));
  drc::complete_params(p, volume);

  req.effects = drc::default_effects(p.projection);
  if (kw.given("normals"))
    req.effects.normals = drc::parse_normal_mode(kw.get<std::string>("normals", ""));
  req.effects.warp = drc::parse_warp(kw.get<std::string>("warp", "nearest"));
  if (kw.given("shading"))
    req.effects.shading = drc::parse_shading(kw.get<std::string>("shading", ""));

  const bool angles = kw.given("azimuth") || kw.given("elevation");
  if (kw.given("direction") && angles)
    throw py::value_error("drc: give either direction or azimuth/elevation, not both");
  const std::int64_t precision = kw.get<std::int64_t>("precision", 1024);
  if (kw.given("direction")) {
    req.direction = ivec3(kw.get<std::vector<std::int64_t>>("direction", {}), "direction");
    req.facts.view_label =
        fmt::format("{},{},{}", req.direction[0], req.direction[1], req.direction[2]);
  } else if (angles) {
    const double az = kw.get<double>("azimuth", 0.0), el = kw.get<double>("elevation", 0.0);
    req.direction = drc::quantize_direction(drc::direction_from_angles(az, el), precision);
    req.facts.angles = std::make_pair(az, el);
    req.facts.view_label = fmt::format("azimuth {} elevation {}", az, el);
    req.facts.precision = precision;
  } else {
    throw py::value_error("drc: give a view: direction=(dx, dy, dz) or azimuth=, elevation=");
  }
  if (req.direction == drc::IVec3{0, 0, 0}) throw py::value_error("drc: zero direction");
  if (kw.given("up")) {
    const drc::IVec3 u = ivec3(kw.get<std::vector<std::int64_t>>("up", {}), "up");
    if (u == drc::IVec3{0, 0, 0}) throw py::value_error("drc: up must not be zero");
    req.up = {static_cast<double>(u[0]), static_cast<double>(u[1]), static_cast<double>(u[2])};
  }
  req.size = kw.get<int>("size", 0);
  if (req.size < 0) throw py::value_error("drc: size must be >= 0");
  req.threads = kw.get<int>("threads", 0);
  if (req.threads < 0) throw py::value_error("drc: threads must be >= 0");
  req.parallel.grain = kw.get<std::int64_t>("grain", 16);
  if (req.parallel.grain < 1) throw py::value_error("drc: grain must be >= 1");
  req.parallel.partitioner = drc::parse_partitioner(kw.get<std::string>("partitioner", "auto"));
  req.repeat = kw.get<int>("repeat", 1);
  if (req.repeat < 1) throw py::value_error("drc: repeat must be >= 1");
  req.verify = kw.get<bool>("verify", false);
  kw.finish();
  req.facts.source = "numpy";
  return req;
}

py::dict render(const py::array& array, const py::kwargs& kwargs, const char* owner,
                bool force_verify) {
  drc::clear_inputs();  // each call is one command of a long-lived process
  const drc::Volume volume = volume_from_array(array);
  Keywords kw(kwargs, owner);
  drc::RenderRequest req = render_request(volume, kw);
  if (force_verify) req.verify = true;
  drc::RenderOutcome job;
  {
    py::gil_scoped_release release;
    job = drc::run_render_job(volume, req);
  }
  const drc::Frame& f = job.frame;
  const drc::ScreenImage& s = f.screen;
  py::dict out;
  if (req.kernel->space == drc::IndexSpace::rays) {
    out["ray_image"] =
        image(drc::ray_projection_values(f.rays, req.params.projection), f.rays.rows, f.rays.cols);
    out["ray_depth"] = image(f.rays.depth, f.rays.rows, f.rays.cols);
  } else {
    out["ray_image"] = py::none();
    out["ray_depth"] = py::none();
  }
  out["depth"] = image(s.depth, s.height, s.width);
  out["shade"] = image(s.shade, s.height, s.width);
  out["value"] = image(s.value, s.height, s.width);
  py::array hit = image(s.hit, s.height, s.width);
  out["hit"] = hit.is_none() ? py::object(py::none()) : py::object(hit.attr("astype")("bool"));
  out["normal"] = image(s.normal, s.height, s.width, 3);
  out["rgb"] = image(s.rgb, s.height, s.width, 3);
  out["record"] = to_python(job.record);
  out["failures"] = job.failures;
  out["ok"] = job.failures.empty();
  return out;
}

py::list kernels() {
  py::list out;
  for (const drc::KernelInfo& k : drc::kernel_table()) {
    py::dict d;
    d["name"] = k.name;
    d["summary"] = k.summary;
    d["source"] = k.source;
    d["integer_only"] = k.integer_only;
    d["exactly_once"] = k.exactly_once;
    d["space"] = k.space == drc::IndexSpace::rays ? "rays" : "pixels";
    d["computes_normals"] = k.computes_normals;
    d["honours_early_termination"] = k.honours_early_termination;
    py::list projections;
    for (auto p : {drc::Projection::first_hit, drc::Projection::mip, drc::Projection::xray,
                   drc::Projection::composite}) {
      if (k.projections & drc::projection_bit(p)) projections.append(drc::projection_name(p));
    }
    d["projections"] = projections;
    d["whole_frame"] = k.whole_frame;
    d["prepares"] = k.prepare != nullptr;
    d["traces"] = k.trace != nullptr;
    d["min_dim"] = k.min_dim;
    d["max_dim"] = k.max_dim;
    out.append(d);
  }
  return out;
}

py::tuple load(drc::VolumeSource source, Keywords& kw) {
  drc::clear_inputs();  // each call is one command of a long-lived process
  if (kw.given("dims")) {
    const py::object d = kw.get<py::object>("dims", py::none());
    source.dims =
        py::isinstance<py::int_>(d)
            ? drc::Dims{d.cast<std::int64_t>(), d.cast<std::int64_t>(), d.cast<std::int64_t>()}
            : [&] {
                const auto v = d.cast<std::vector<std::int64_t>>();
                if (v.size() != 3) throw py::value_error("drc: dims needs 3 values");
                return drc::Dims{v[0], v[1], v[2]};
              }();
  }
  if (kw.given("dtype")) source.dtype = drc::parse_dtype(kw.get<std::string>("dtype", ""));
  source.format = kw.get<std::string>("format", "");
  source.seed = kw.get<std::uint64_t>("seed", 1);
  const double gib = kw.get<double>("max_memory", 16.0);
  if (!(gib > 0) || !std::isfinite(gib)) throw py::value_error("drc: max_memory must be > 0 GiB");
  source.max_bytes = static_cast<std::uint64_t>(gib * 1073741824.0);
  for (const auto& [k, v] : kw.get<std::map<std::string, py::object>>("params", {})) {
    source.params[k] = py::str(v).cast<std::string>();
  }
  if (kw.given("resample")) {
    const auto v = kw.get<std::vector<std::int64_t>>("resample", {});
    if (v.size() != 3) throw py::value_error("drc: resample needs 3 values (nx, ny, nz)");
    source.resample = drc::Dims{v[0], v[1], v[2]};
  }
  source.filter = drc::parse_filter(kw.get<std::string>("filter", "trilinear"));
  kw.finish();
  std::vector<std::string> notes;
  source.on_note = [&notes](const std::string& n) { notes.push_back(n); };
  drc::LoadedVolume loaded;
  {
    py::gil_scoped_release release;
    loaded = drc::load_volume(source);
  }
  py::dict meta;
  meta["source"] = source.describe();
  meta["format"] = loaded.format;
  meta["dtype"] = drc::dtype_name(loaded.volume.dtype());
  meta["dims"] = loaded.volume.dims();
  meta["spacing"] = loaded.spacing;
  meta["spacing_unit"] = loaded.spacing_unit;
  meta["origin"] = loaded.origin;
  meta["axes"] = loaded.axes;
  for (const auto& n : loaded.notes) notes.push_back(n);
  meta["notes"] = notes;
  return py::make_tuple(array_from_volume(std::move(loaded.volume)), meta);
}

py::dict run(const py::object& config, const py::kwargs& kwargs) {
  drc::clear_inputs();  // each call is one command of a long-lived process
  Keywords kw(kwargs, "drc.run");
  drc::RunOptions options;
  options.force = kw.get<bool>("force", false);
  options.quiet = kw.get<bool>("quiet", false);
  kw.finish();
  const drc::Config cfg = py::isinstance<py::str>(config)
                              ? drc::load_config(config.cast<std::string>())
                              : drc::parse_config(from_python(config));
  options.command_line = "python: drc.run";
  std::atomic<bool> stop{false};
  options.stop = &stop;
  std::future<drc::RunSummary> result;
  bool interrupted_by_user = false;
  {
    py::gil_scoped_release release;
    result = std::async(std::launch::async, [&] { return drc::run_experiment(cfg, options); });
    while (result.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {  // Ctrl-C: stop after the current case, keep the file
        stop.store(true);
        interrupted_by_user = true;
        PyErr_Clear();
      }
    }
  }
  const drc::RunSummary s = result.get();  // rethrows the sweep's error, if any
  if (interrupted_by_user) {
    PyErr_SetString(PyExc_KeyboardInterrupt,
                    fmt::format("drc.run stopped after {} of {} cases; the results file is valid "
                                "and a rerun resumes",
                                s.ran + s.skipped, s.total)
                        .c_str());
    throw py::error_already_set();
  }
  py::dict out;
  out["total"] = s.total;
  out["ran"] = s.ran;
  out["reused"] = s.skipped;
  out["verify_failures"] = s.verify_failures;
  out["interrupted"] = s.interrupted;
  out["output"] = cfg.output;
  return out;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "drc: discrete (Figueiredo-Reveilles) volume ray casting, its kernels and harness";
  m.def("kernels", &kernels, "The kernel registry: one dict of metadata per kernel.");
  m.def(
      "load",
      [](const std::string& path, const py::kwargs& kwargs) {
        Keywords kw(kwargs, "drc.load");
        drc::VolumeSource source;
        source.file = path;
        return load(source, kw);
      },
      py::arg("path"),
      "load(path, format=None, dims=None, dtype=None, max_memory=16, params=None, resample=None, "
      "filter='trilinear') -> (array of shape (nz, ny, nx), metadata dict). Any format drc reads "
      "(raw, NRRD, NIfTI, PDB, XYZ, ...).");
  m.def(
      "scene",
      [](const std::string& name, const py::kwargs& kwargs) {
        Keywords kw(kwargs, "drc.scene");
        drc::VolumeSource source;
        source.scene = name;
        if (!kw.given("dims")) throw py::value_error("drc.scene: give dims=N or dims=(nx, ny, nz)");
        return load(source, kw);
      },
      py::arg("name"),
      "scene(name, dims=N or (nx, ny, nz), seed=1, params=None) -> (array, metadata): a built-in "
      "scene or generator (c60, molecule, spheres, cloud, ...).");
  m.def(
      "render",
      [](const py::array& v, const py::kwargs& kw) { return render(v, kw, "drc.render", false); },
      py::arg("volume"),
      "render(volume, direction=(dx, dy, dz) | azimuth=, elevation=, kernel='fr_ray', "
      "threshold=1, projection='first_hit', threads=0, verify=False, size=0, up=None, grain=16, "
      "partitioner='auto', early_termination=True, skip='bbox,bricks', step=0.5, refine=True, "
      "normals=None, warp='nearest', shading=None, attenuation=0, opacity_threshold=0.99, "
      "transfer_function=None, precision=1024, repeat=1) -> dict with ray_image, ray_depth, depth, "
      "shade, value, hit, normal, rgb (numpy arrays or None), record (the CLI's JSON record as a "
      "dict), ok and failures. volume: C-contiguous uint8/uint16/float32 array of shape "
      "(nz, ny, nx), read in place.");
  m.def(
      "verify",
      [](const py::array& v, const py::kwargs& kw) { return render(v, kw, "drc.verify", true); },
      py::arg("volume"),
      "verify(volume, **render keywords): render with verify=True; 'ok' is the verdict, "
      "record['visits'] holds the histogram and the exactly-once verdicts.");
  m.def("run", &run, py::arg("config"),
        "run(config_path_or_dict, force=False, quiet=False) -> summary dict. Ctrl-C stops after "
        "the current case (KeyboardInterrupt); the results file stays valid and resumable.");
}
