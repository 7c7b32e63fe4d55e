// airlane's Python module (_airlane): the batch simulator as numpy views of its own buffers, the
// trained policy's batched inference, and whole-episode evaluation, all on the C++ code the CLI runs.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <optional>

#include "core/atmosphere.hpp"
#include "core/generate.hpp"
#include "core/scenario.hpp"
#include "kernels/control.hpp"
#include "kernels/events.hpp"
#include "kernels/runner.hpp"
#include "kernels/step.hpp"
#include "output/replay.hpp"
#include "output/tables.hpp"
#include "train/evaluate.hpp"
#include "train/policy.hpp"
#include "train/ppo.hpp"

namespace py = pybind11;
using namespace airlane;

namespace {

// every error a user can cause becomes ValueError (bad values) or RuntimeError (wrong state)
[[noreturn]] void value_error(const std::string& what) { throw py::value_error(what); }

kernels::Impl parse_impl(const std::string& s) {
  if (s == "simd") return kernels::Impl::kSimd;
  if (s == "scalar") return kernels::Impl::kScalar;
  value_error("impl: expected \"simd\" or \"scalar\", got \"" + s + "\"");
}

// "" (none) or a shield's name (kernels::parse_shield, as tools --shield; InputError -> ValueError)
std::optional<kernels::Shield> parse_shield(const std::string& s) {
  if (s.empty()) return std::nullopt;
  return kernels::parse_shield(s, "shield");
}

// a built-in name or file, in the world `uncertainty` names ("" = the scenario's; tools::in_world)
core::Scenario scenario_of(const std::string& name_or_path, const std::string& uncertainty = "") {
  core::Scenario sc = core::load_scenario(name_or_path);
  return uncertainty.empty() ? sc : core::patch_uncertainty(std::move(sc), uncertainty, "uncertainty");
}

// the batch simulator; arrays handed out are views of its buffers (valid until the next step or reset)
class VecEnv {
 public:
  VecEnv(const std::string& scenario, int num_envs, uint64_t seed, int threads, const std::string& impl,
         const std::string& uncertainty, const std::string& shield)
      : sec_(core::build_sector(scenario_of(scenario, uncertainty))),
        seed_(seed),
        threads_(threads),
        impl_(parse_impl(impl)),
        shield_(parse_shield(shield)) {
    if (num_envs < 1 || num_envs > (1 << 20))
      value_error("num_envs: expected 1 to 1048576, got " + std::to_string(num_envs));
    if (threads < 0) value_error("threads: expected >= 0 (0 = all cores)");
    num_envs_ = num_envs;
    kernels::init_batch(b_, sec_, num_envs_, seed_);
    actions_.assign(b_.n_lanes(), 1);
    truncated_.assign(b_.n_lanes(), 0.0f);
    shielded_.assign(b_.n_lanes(), 0.0f);
  }

  py::tuple reset(py::object self, std::optional<uint64_t> seed) {
    check_open();
    if (seed) seed_ = *seed;
    kernels::init_batch(b_, sec_, num_envs_, seed_);
    kernels::observe_all(b_, sec_, impl_);
    started_ = true;
    if (rec_) rec_->start(b_);
    return py::make_tuple(slot_view<float>(self, b_.obs.data(), b_.n_obs), info(self));
  }

  // the HTML replay of instance 0: recorded from now (or from the first reset) and from every
  // reset on, one frame per step, until its episode ends
  void record_replay() {
    if (!rec_) rec_ = std::make_unique<output::ReplayRecorder>(sec_);
    if (started_) rec_->start(b_);
  }
  std::string replay_html(const std::string& controller) const {
    if (!rec_ || rec_->frames().empty())
      throw std::runtime_error("replay_html: nothing recorded: call record_replay() before reset()");
    return rec_->html(controller, seed_);
  }

  py::tuple step(py::object self, py::handle actions) {
    check_open();
    if (!started_) throw std::runtime_error("VecEnv.step before reset(): call reset() first");
    read_actions(actions);
    {
      py::gil_scoped_release nogil;
      if (shield_) apply_shield();
      kernels::step(b_, sec_, actions_.data(), impl_, threads_);
    }
    if (rec_) rec_->on_step(b_, actions_.data());
    return py::make_tuple(slot_view<float>(self, b_.obs.data(), b_.n_obs), slot_view<float>(self, b_.reward.data()),
                          slot_view<float>(self, b_.departed.data()), slot_view<float>(self, truncated_.data()),
                          info(self));
  }

  void close() { closed_ = true; }
  std::string shield() const { return shield_ ? kernels::shield_name(*shield_) : ""; }  // "" when none
  int64_t interventions() const { return interventions_; }  // actions the shield replaced so far
  int64_t decisions() const { return decisions_; }          // aircraft-decisions it saw
  int num_envs() const { return num_envs_; }
  int max_aircraft() const { return b_.n_slot; }
  int obs_dim() const { return b_.n_obs; }
  const core::Sector& sector() const { return sec_; }
  core::BatchState& state() { return b_; }
  bool closed() const { return closed_; }
  std::vector<int> slot_route() const { return sec_.slot_route; }
  std::vector<std::string> route_names() const {
    std::vector<std::string> n;
    for (const auto& r : sec_.scenario.routes) n.push_back(r.name);
    return n;
  }
  std::string scenario_json() const { return core::scenario_to_json(sec_.scenario); }
  // slots (E, S) whose aircraft need an action now
  py::array_t<float> active(py::object self) { return slot_view<float>(self, b_.active.data()); }
  // per slot of instance e: x, y, along [nm], TAS and CAS [kt], conflicted, active, id, and the same
  // of the aircraft that departed from it in the last step (dep_*); copies
  py::dict aircraft(int e) {
    if (e < 0 || e >= num_envs_) value_error("env index out of range");
    py::dict d;
    const int S = b_.n_slot;
    py::array_t<float> x(S), y(S), along(S), tas(S), cas(S), conf(S), act(S);
    py::array_t<int32_t> id(S);
    py::array_t<float> dx(S), dy(S), dalong(S), dtas(S), dcas(S), dconf(S);
    for (int s = 0; s < S; ++s) {
      std::size_t i = b_.slot_index(s, e);
      x.mutable_at(s) = b_.x[i], y.mutable_at(s) = b_.y[i], along.mutable_at(s) = b_.along[i];
      tas.mutable_at(s) = b_.tas[i];
      cas.mutable_at(s) = float(core::tas_to_cas_kt(b_.tas[i], sec_.scenario.flight_level));
      conf.mutable_at(s) = b_.conflicted[i], act.mutable_at(s) = b_.active[i], id.mutable_at(s) = b_.ac_id[i];
      dx.mutable_at(s) = b_.dep_x[i], dy.mutable_at(s) = b_.dep_y[i], dalong.mutable_at(s) = b_.dep_along[i];
      dtas.mutable_at(s) = b_.dep_tas[i];
      dcas.mutable_at(s) = float(core::tas_to_cas_kt(b_.dep_tas[i], sec_.scenario.flight_level));
      dconf.mutable_at(s) = b_.dep_conflicted[i];
    }
    // the final state of the aircraft that left the slot during the last step
    d["dep_x_nm"] = dx, d["dep_y_nm"] = dy, d["dep_along_nm"] = dalong, d["dep_tas_kt"] = dtas, d["dep_cas_kt"] = dcas;
    d["dep_conflicted"] = dconf;
    d["x_nm"] = x, d["y_nm"] = y, d["along_nm"] = along, d["tas_kt"] = tas, d["cas_kt"] = cas;
    d["conflicted"] = conf, d["active"] = act, d["ac_id"] = id;
    return d;
  }

 private:
  void check_open() const {
    if (closed_) throw std::runtime_error("VecEnv is closed");
  }

  // (E, S, k) view of an array laid out [k][slot][env] (k = 0: (E, S)). Read-only: the views are
  // the simulator's own state (the step leaves an empty slot's observation rows as they are)
  template <class T>
  py::array_t<T> slot_view(py::object self, const T* data, int k = 0) const {
    const py::ssize_t P = b_.n_env_pad, S = b_.n_slot, sz = sizeof(T);
    if (k == 0) return read_only(py::array_t<T>({py::ssize_t(num_envs_), S}, {sz, P * sz}, data, self));
    return read_only(py::array_t<T>({py::ssize_t(num_envs_), S, py::ssize_t(k)}, {sz, P * sz, P * S * sz}, data, self));
  }
  template <class T>
  py::array_t<T> env_view(py::object self, const T* data) const {
    return read_only(py::array_t<T>({py::ssize_t(num_envs_)}, {py::ssize_t(sizeof(T))}, data, self));
  }
  template <class A>
  static A read_only(A a) {
    a.attr("setflags")(py::arg("write") = false);
    return a;
  }

  py::dict info(py::object self) const {
    py::dict d;
    d["active"] = slot_view<float>(self, b_.active.data());
    d["acted"] = slot_view<float>(self, b_.acted.data());
    d["fresh"] = slot_view<float>(self, b_.fresh.data());
    d["departed"] = slot_view<float>(self, b_.departed.data());
    d["ac_id"] = slot_view<int32_t>(self, b_.ac_id.data());
    d["dep_ac_id"] = slot_view<int32_t>(self, b_.dep_ac_id.data());
    d["closest_nm"] = slot_view<float>(self, b_.closest.data());
    // what each flight cost so far (fuel [kg], advisories), and of the aircraft that left during
    // the step: its fuel, advisories and delay against its nominal time [s] (NaN when removed)
    d["fuel_kg"] = slot_view<float>(self, b_.fuel_kg.data());
    d["advisories"] = slot_view<float>(self, b_.n_adv.data());
    d["dep_fuel_kg"] = slot_view<float>(self, b_.dep_fuel.data());
    d["dep_advisories"] = slot_view<float>(self, b_.dep_adv.data());
    d["dep_delay_s"] = slot_view<float>(self, b_.dep_delay.data());
    d["los"] = slot_view<float>(self, b_.los_step.data());
    if (shield_) d["shielded"] = slot_view<float>(self, shielded_.data());  // 1: the shield replaced its action
    d["nb_mask"] = slot_view<float>(self, b_.nb_mask.data(), b_.n_nb);
    d["episode"] = env_view<int32_t>(self, b_.episode.data());
    d["episode_done"] = env_view<uint8_t>(self, b_.episode_done.data());
    d["t_s"] = env_view<double>(self, b_.t_end_s.data());
    return d;
  }

 public:
  // metrics of the episode that ended on the last step, per instance (valid where episode_done)
  py::dict finished() const {
    py::dict d;
    const int E = num_envs_;
#define AIRLANE_FIELD(type, name)                                                   \
  {                                                                                 \
    py::array_t<type> a(E);                                                         \
    for (int e = 0; e < E; ++e) a.mutable_at(e) = b_.finished[std::size_t(e)].name; \
    d[#name] = a;                                                                   \
  }
    AIRLANE_METRIC_FIELDS(AIRLANE_FIELD)
#undef AIRLANE_FIELD
    return d;
  }

 private:
  template <class T>
  void copy_actions(const py::array& a) {
    auto v = a.unchecked<T, 2>();
    const int S = b_.n_slot;
    const std::size_t P = std::size_t(b_.n_env_pad);
    T bad = 0;
    bool any_bad = false;
    for (int e = 0; e < num_envs_; ++e) {
      for (int s = 0; s < S; ++s) {
        T x = v(e, s);
        if (x < 0 || x > 2) any_bad = true, bad = x;
        actions_[std::size_t(s) * P + e] = int32_t(x);
      }
    }
    if (any_bad)
      value_error("actions: expected values in {0, 1, 2} (slow, hold, fast), got " + std::to_string(int64_t(bad)));
  }

  // the shield (kernels::shield_actions) over the actions given; shielded_ marks the slots whose
  // action it replaced
  void apply_shield() {
    before_ = actions_;
    interventions_ += kernels::shield_actions(*shield_, b_, sec_, actions_.data());
    for (std::size_t i = 0; i < actions_.size(); ++i) shielded_[i] = actions_[i] != before_[i] ? 1.0f : 0.0f;
    for (int e = 0; e < b_.n_env; ++e) decisions_ += b_.n_active[e];
  }

  void read_actions(py::handle h) {
    if (!py::isinstance<py::array>(h))
      value_error("actions: expected a numpy array of integers, shape (num_envs, max_aircraft)");
    py::array a = py::reinterpret_borrow<py::array>(h);
    char kind = a.dtype().kind();
    if (kind != 'i' && kind != 'u') {
      value_error(std::string("actions: expected an integer dtype, got ") + std::string(py::str(a.dtype())));
    }
    if (a.ndim() != 2 || a.shape(0) != num_envs_ || a.shape(1) != b_.n_slot) {
      std::string got = "(";
      for (py::ssize_t k = 0; k < a.ndim(); ++k) got += (k ? ", " : "") + std::to_string(a.shape(k));
      value_error("actions: expected shape (" + std::to_string(num_envs_) + ", " + std::to_string(b_.n_slot) +
                  "), got " + got + (a.ndim() == 1 ? ",)" : ")"));
    }
    switch (a.dtype().itemsize() * (kind == 'u' ? -1 : 1)) {
      case 1:
        copy_actions<int8_t>(a);
        break;
      case 2:
        copy_actions<int16_t>(a);
        break;
      case 4:
        copy_actions<int32_t>(a);
        break;
      case 8:
        copy_actions<int64_t>(a);
        break;
      case -1:
        copy_actions<uint8_t>(a);
        break;
      case -2:
        copy_actions<uint16_t>(a);
        break;
      case -4:
        copy_actions<uint32_t>(a);
        break;
      case -8:
        copy_actions<uint64_t>(a);
        break;
      default:
        value_error("actions: unsupported integer width");
    }
  }

  core::Sector sec_;
  core::BatchState b_;
  core::AlignedVec<int32_t> actions_;
  core::AlignedVec<float> truncated_;  // always 0: episodes end by themselves (all aircraft out)
  uint64_t seed_;
  int num_envs_ = 0, threads_ = 0;
  kernels::Impl impl_;
  std::optional<kernels::Shield> shield_;
  core::AlignedVec<int32_t> before_;  // the actions given, before the shield
  core::AlignedVec<float> shielded_;
  int64_t interventions_ = 0, decisions_ = 0;
  bool started_ = false, closed_ = false;
  std::unique_ptr<output::ReplayRecorder> rec_;
};

// a trained policy (checkpoint) with the C++ batched inference
class PyPolicy {
 public:
  PyPolicy(const std::string& path, const std::string& precision, int threads)
      : lp_(train::load_policy(path, threads, train::runnable(train::parse_net_impl(precision)))) {}
  int obs_dim() const { return lp_.policy->shape().inputs(); }
  std::string precision() const { return train::net_impl_name(lp_.policy->impl()); }
  std::string scenario_json() const { return lp_.scenario_json; }
  train::Policy& policy() { return *lp_.policy; }

  // (B, obs_dim) float32 -> probabilities (B, 3) and values (B,)
  py::tuple probs(py::handle h) {
    if (!py::isinstance<py::array>(h)) value_error("obs: expected a numpy array (batch, obs_dim)");
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(h);
    if (!a || a.ndim() != 2 || a.shape(1) != obs_dim()) {
      value_error("obs: expected shape (batch, " + std::to_string(obs_dim()) + ") of floats");
    }
    const int n = int(a.shape(0)), F = obs_dim();
    py::array_t<float> p({py::ssize_t(n), py::ssize_t(3)});
    py::array_t<float> v{py::ssize_t(n)};
    auto in = a.unchecked<2>();
    train::MatX<float> x(std::max(n, 1), F), out(std::max(n, 1), 4);
    for (int r = 0; r < n; ++r)
      for (int f = 0; f < F; ++f) x(r, f) = in(r, f);
    {
      py::gil_scoped_release nogil;
      if (n > 0) lp_.policy->infer(x, n, out);
    }
    auto pm = p.mutable_unchecked<2>();
    auto vm = v.mutable_unchecked<1>();
    for (int r = 0; r < n; ++r) {
      float z[3] = {out(r, 0), out(r, 1), out(r, 2)}, lp[3];
      train::log_softmax(z, 3, lp);
      for (int k = 0; k < 3; ++k) pm(r, k) = std::exp(lp[k]);
      vm(r) = out(r, 3);
    }
    return py::make_tuple(p, v);
  }

 private:
  train::LoadedPolicy lp_;
};

// a Python callable as a controller: f(obs (E, S, K) view, active (E, S) view) -> actions (E, S)
class CallableController : public kernels::Controller {
 public:
  explicit CallableController(py::function f) : f_(std::move(f)) {}
  void act(const core::BatchState& b, const core::Sector&, int32_t* actions) override {
    const py::ssize_t E = b.n_env, S = b.n_slot, P = b.n_env_pad, K = b.n_obs;
    py::array_t<float> obs({E, S, K}, {py::ssize_t(4), P * 4, P * S * 4}, b.obs.data(), py::none());
    py::array_t<float> mask({E, S}, {py::ssize_t(4), P * 4}, b.active.data(), py::none());
    py::object r = f_(obs, mask);
    auto a = py::array_t<int64_t, py::array::forcecast>::ensure(r);
    if (!a || a.ndim() != 2 || a.shape(0) != E || a.shape(1) != S) {
      value_error("policy callable: expected it to return integer actions of shape (" + std::to_string(E) + ", " +
                  std::to_string(S) + ")");
    }
    auto v = a.unchecked<2>();
    for (py::ssize_t e = 0; e < E; ++e) {
      for (py::ssize_t s = 0; s < S; ++s) {
        int64_t x = v(e, s);
        if (x < 0 || x > 2) value_error("policy callable: actions must be in {0, 1, 2}, got " + std::to_string(x));
        actions[s * P + e] = int32_t(x);
      }
    }
  }

 private:
  py::function f_;
};

// a Policy's episodes run without the GIL, spread over ranks (as train::evaluate_policy); a
// callable's hold it (they call into Python)
std::vector<kernels::EpisodeRecord> run(const core::Sector& sec, kernels::Controller& ctl,
                                        const kernels::RunOptions& ro, py::handle policy) {
  if (py::isinstance<PyPolicy>(policy)) {
    py::gil_scoped_release nogil;
    return train::run_episodes_spread(sec, ctl, ro);
  }
  return kernels::run_episodes(sec, ctl, ro);
}

// the same metrics as `airlane eval --json` (its controllers' entries)
py::object evaluate(py::object policy, const std::string& scenario, int episodes, uint64_t seed, int threads,
                    bool baselines, const std::string& uncertainty, const std::string& shield) {
  if (episodes < 1) value_error("episodes: expected at least 1");
  const std::optional<kernels::Shield> shielded = parse_shield(shield);
  core::Scenario sc = scenario_of(scenario, uncertainty);
  if (py::isinstance<PyPolicy>(policy)) sc = train::observed_by(sc, policy.cast<PyPolicy&>().policy().shape());
  core::Sector sec = core::build_sector(sc);
  std::vector<output::ControllerResult> res;
  kernels::RunOptions ro;
  ro.envs = episodes, ro.episodes = 1, ro.seed = seed, ro.threads = threads;
  std::unique_ptr<kernels::Controller> ctl;
  std::string name;
  if (py::isinstance<PyPolicy>(policy)) {
    ctl = std::make_unique<train::PolicyController>(policy.cast<PyPolicy&>().policy(), true, seed);
    name = "learned (greedy)";
  } else if (py::isinstance<py::function>(policy)) {
    ctl = std::make_unique<CallableController>(policy.cast<py::function>());
    name = "policy";
  } else {
    value_error("policy: expected an airlane.Policy or a callable obs, mask -> actions");
  }
  if (shielded) {  // the controller behind the shield, as `airlane eval --shield S` flies it and names it
    kernels::ShieldedController sh(std::move(ctl), *shielded);
    res.push_back(
        {(name == "policy" ? name : std::string("learned")) + " + shield " + shield, run(sec, sh, ro, policy), 0.0});
    res.back().shield_rate = sh.rate();
  } else {
    res.push_back({name, run(sec, *ctl, ro, policy)});
  }
  if (baselines) {
    py::gil_scoped_release nogil;
    res.push_back({"rule", train::evaluate_baseline(sec, kernels::Baseline::kRule, episodes, seed, threads)});
    res.push_back({"hold", train::evaluate_baseline(sec, kernels::Baseline::kHold, episodes, seed, threads)});
  }
  return py::module_::import("json").attr("loads")(output::episode_json(sec, res));
}

// the native vectorized step on `envs` instances, pre-drawn random actions, agent-steps per second
// (the reference for VecEnv's speed through Python)
double native_steps_per_s(const std::string& scenario, int envs, int steps, int threads, uint64_t seed) {
  core::Sector sec = core::build_sector(scenario_of(scenario));
  core::BatchState b;
  kernels::init_batch(b, sec, envs, seed);
  kernels::observe_all(b, sec, kernels::Impl::kSimd);
  std::vector<core::AlignedVec<int32_t>> pool(16, core::AlignedVec<int32_t>(b.n_lanes(), 1));
  for (auto& a : pool) kernels::random_actions(b, sec, a.data());
  py::gil_scoped_release nogil;
  double agent_steps = 0;
  auto t0 = std::chrono::steady_clock::now();
  for (int t = 0; t < steps; ++t) {
    for (int e = 0; e < b.n_env; ++e) agent_steps += b.n_active[e];
    kernels::step(b, sec, pool[std::size_t(t % 16)].data(), kernels::Impl::kSimd, threads);
  }
  return agent_steps / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// InputError / IoError of the C++ side as ValueError / OSError
void translate(std::exception_ptr p) {
  try {
    if (p) std::rethrow_exception(p);
  } catch (const core::InputError& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const core::IoError& e) {
    PyErr_SetString(PyExc_OSError, e.what());
  }
}

}  // namespace

PYBIND11_MODULE(_airlane, m) {
  m.doc() = "airlane's C++ core: the batch sector simulator, policies and evaluation";
  py::register_exception_translator(&translate);
  py::class_<VecEnv>(m, "VecEnv")
      .def(py::init<const std::string&, int, uint64_t, int, const std::string&, const std::string&,
                    const std::string&>(),
           py::arg("scenario"), py::arg("num_envs") = 64, py::arg("seed") = 0, py::arg("threads") = 0,
           py::arg("impl") = "simd", py::arg("uncertainty") = "", py::arg("shield") = "")
      .def(
          "reset", [](py::object self, std::optional<uint64_t> seed) { return self.cast<VecEnv&>().reset(self, seed); },
          py::arg("seed") = py::none())
      .def(
          "step", [](py::object self, py::handle a) { return self.cast<VecEnv&>().step(self, a); }, py::arg("actions"))
      .def("close", &VecEnv::close)
      .def("record_replay", &VecEnv::record_replay)
      .def("replay_html", &VecEnv::replay_html, py::arg("controller") = "python")
      .def("finished", &VecEnv::finished)
      .def("aircraft", &VecEnv::aircraft, py::arg("env"))
      .def("active", [](py::object self) { return self.cast<VecEnv&>().active(self); })
      .def_property_readonly("shield", &VecEnv::shield)
      .def_property_readonly("interventions", &VecEnv::interventions)
      .def_property_readonly("decisions", &VecEnv::decisions)
      .def_property_readonly("num_envs", &VecEnv::num_envs)
      .def_property_readonly("max_aircraft", &VecEnv::max_aircraft)
      .def_property_readonly("obs_dim", &VecEnv::obs_dim)
      .def_property_readonly("closed", &VecEnv::closed)
      .def_property_readonly("slot_route", &VecEnv::slot_route)
      .def_property_readonly("route_names", &VecEnv::route_names)
      .def_property_readonly("scenario_json", &VecEnv::scenario_json);
  py::class_<PyPolicy>(m, "Policy")
      .def(py::init<const std::string&, const std::string&, int>(), py::arg("checkpoint"),
           py::arg("precision") = "fp32", py::arg("threads") = 0)
      .def("probs", &PyPolicy::probs, py::arg("obs"))
      .def_property_readonly("obs_dim", &PyPolicy::obs_dim)
      .def_property_readonly("precision", &PyPolicy::precision)
      .def_property_readonly("scenario_json", &PyPolicy::scenario_json);
  m.def("evaluate", &evaluate, py::arg("policy"), py::arg("scenario"), py::arg("episodes") = 200,
        py::arg("seed") = 2024, py::arg("threads") = 0, py::arg("baselines") = false, py::arg("uncertainty") = "",
        py::arg("shield") = "");
  m.def("native_steps_per_s", &native_steps_per_s, py::arg("scenario"), py::arg("envs") = 4096, py::arg("steps") = 200,
        py::arg("threads") = 0, py::arg("seed") = 1);
  m.def(
      "generate_scenario",
      [](uint64_t seed) { return core::scenario_to_json(core::generate_scenario(core::Family{}, seed)); },
      py::arg("seed"));
  m.def("builtin_scenarios", &core::builtin_scenario_names);
}
