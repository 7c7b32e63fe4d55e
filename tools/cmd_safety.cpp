// `airlane safety`: many episodes streamed through one batch in constant memory (under mpirun
// each rank streams its block of the instances); loss-of-separation
// and NMAC-like rates per flight and per flight hour with exact 95 % intervals, the closest
// approaches, and the worst encounters with what `airlane render` needs to replay each one.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <type_traits>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/signals.hpp"
#include "core/stats.hpp"
#include "core/threads.hpp"
#include "tools/commands.hpp"
#include "train/comm.hpp"
#include "train/policy.hpp"

namespace airlane::tools {

namespace {

struct Encounter {
  double d_nm = 0, t_s = 0;
  int instance = 0, episode = 0, ac_a = -1, ac_b = -1;
};

struct Tally {
  int64_t episodes = 0, flights = 0, goals = 0, los_pairs = 0, conflicted = 0, nmac = 0;
  int64_t decisions = 0, interventions = 0;
  double flight_s = 0;
  std::array<int64_t, core::kWatchBins> hist{};
  std::vector<Encounter> worst;  // ascending closest approach, at most `keep`
};

// the order of the worst encounters: closest first, ties by instance, then episode (a total order,
// so each rank's first `keep` merge into one process's)
bool closer(const Encounter& x, const Encounter& y) {
  if (x.d_nm != y.d_nm) return x.d_nm < y.d_nm;
  return x.instance != y.instance ? x.instance < y.instance : x.episode < y.episode;
}

// one finished episode of instance e into the tally
void add_episode(Tally& t, const core::BatchState& b, int e, int keep) {
  const core::EpisodeMetrics& m = b.finished[e];
  t.episodes++;
  t.flights += m.spawned;
  t.goals += m.goals;
  t.los_pairs += m.los_pairs;
  t.conflicted += m.conflicted;
  t.nmac += b.nmac_fin[e];
  t.flight_s += b.flight_s_fin[e];
  for (int k = 0; k < core::kWatchBins; ++k) t.hist[k] += b.watch_hist_fin[std::size_t(k) * b.n_env_pad + e];
  if (keep > 0 && b.worst_fin_a[e] >= 0) {
    Encounter enc{std::sqrt(double(b.worst_fin_d2[e])),
                  double(b.worst_fin_t[e]),
                  b.first_env + e,
                  b.episode[e] - 1,
                  b.worst_fin_a[e],
                  b.worst_fin_b[e]};
    auto at = std::upper_bound(t.worst.begin(), t.worst.end(), enc, closer);
    if (int(at - t.worst.begin()) < keep) {
      t.worst.insert(at, enc);
      if (int(t.worst.size()) > keep) t.worst.pop_back();
    }
  }
}

// the worst encounters in that order, at most `keep`
void keep_worst(std::vector<Encounter>& w, int keep) {
  std::sort(w.begin(), w.end(), closer);
  if (int(w.size()) > keep) w.resize(std::size_t(keep));
}

// every rank's tally summed (counts exactly; flight seconds in rank order), on every rank
Tally merge_ranks(const Tally& mine, const train::Comm& comm, int keep) {
  if (comm.size() == 1) return mine;
  static_assert(std::is_trivially_copyable_v<Encounter>);
  std::string bytes;
  auto put = [&](const void* p, std::size_t n) { bytes.append(static_cast<const char*>(p), n); };
  const int64_t counts[] = {mine.episodes,  mine.flights,       mine.goals,
                            mine.los_pairs, mine.conflicted,    mine.nmac,
                            mine.decisions, mine.interventions, int64_t(mine.worst.size())};
  put(counts, sizeof counts);
  put(&mine.flight_s, sizeof mine.flight_s);
  put(mine.hist.data(), sizeof mine.hist);
  put(mine.worst.data(), sizeof(Encounter) * mine.worst.size());
  Tally t;
  for (const std::string& b : comm.allgather_bytes(bytes)) {
    int64_t c[9];
    double fs;
    std::array<int64_t, core::kWatchBins> h;
    std::size_t pos = 0;
    std::memcpy(c, b.data(), sizeof c), pos += sizeof c;
    std::memcpy(&fs, b.data() + pos, sizeof fs), pos += sizeof fs;
    std::memcpy(h.data(), b.data() + pos, sizeof h), pos += sizeof h;
    t.episodes += c[0], t.flights += c[1], t.goals += c[2], t.los_pairs += c[3], t.conflicted += c[4];
    t.nmac += c[5], t.decisions += c[6], t.interventions += c[7];
    t.flight_s += fs;
    for (int k = 0; k < core::kWatchBins; ++k) t.hist[k] += h[k];
    const std::size_t n = std::size_t(c[8]);
    std::size_t at = t.worst.size();
    t.worst.resize(at + n);
    std::memcpy(static_cast<void*>(t.worst.data() + at), b.data() + pos, sizeof(Encounter) * n);
  }
  keep_worst(t.worst, keep);
  return t;
}

std::string clock(double s) {
  long v = long(s + 0.5);
  return v >= 3600 ? fmt::format("{}:{:02d}:{:02d}", v / 3600, (v / 60) % 60, v % 60)
                   : fmt::format("{}:{:02d}", v / 60, v % 60);
}

struct Rates {
  core::Interval per_flight, per_hour;
};

Rates rates(int64_t k, const Tally& t) {
  return {core::clopper_pearson(k, std::max<int64_t>(t.flights, 1)),
          core::poisson_rate(k, std::max(t.flight_s / 3600.0, 1e-9))};
}

nlohmann::json to_json(const Tally& t, const std::string& controller, const std::string& scenario_arg,
                       const std::string& controller_flags, const core::Scenario& sc, uint64_t seed, double nmac_nm,
                       double watch_nm, bool complete, double wall_s) {
  const double hours = t.flight_s / 3600.0;
  auto event = [&](int64_t k) {
    Rates r = rates(k, t);
    return nlohmann::json{{"count", k},
                          {"per_flight", double(k) / double(std::max<int64_t>(t.flights, 1))},
                          {"per_flight_95", {r.per_flight.lo, r.per_flight.hi}},
                          {"per_flight_hour", hours > 0 ? double(k) / hours : 0.0},
                          {"per_flight_hour_95", {r.per_hour.lo, r.per_hour.hi}}};
  };
  nlohmann::json worst = nlohmann::json::array();
  for (const auto& w : t.worst) {
    worst.push_back({{"closest_nm", w.d_nm},
                     {"t_s", w.t_s},
                     {"seed", seed},
                     {"instance", w.instance},
                     {"episode", w.episode},
                     {"aircraft", {w.ac_a, w.ac_b}},
                     {"render", fmt::format("airlane render --scenario {} --seed {} --instance {} --episode {}{}",
                                            scenario_arg, seed, w.instance, w.episode, controller_flags)}});
  }
  nlohmann::json hist = nlohmann::json::array();
  for (int k = 0; k < core::kWatchBins; ++k) hist.push_back(t.hist[k]);
  return {{"controller", controller},
          {"scenario", sc.name},
          {"world", world_name(sc)},
          {"seed", seed},
          {"complete", complete},
          {"episodes", t.episodes},
          {"flights", t.flights},
          {"flight_hours", hours},
          {"goals", t.goals},
          {"los", event(t.los_pairs)},
          {"nmac", event(t.nmac)},
          {"nmac_nm", nmac_nm},
          {"conflicted", t.conflicted},
          {"shield_interventions", t.interventions},
          {"shield_intervention_rate", t.decisions > 0 ? double(t.interventions) / double(t.decisions) : 0.0},
          {"closest_approach_histogram", {{"bin_nm", watch_nm / core::kWatchBins}, {"pairs", hist}}},
          {"worst", worst},
          {"wall_s", wall_s},
          {"episodes_per_s", wall_s > 0 ? double(t.episodes) / wall_s : 0.0}};
}

std::string html_page(const nlohmann::json& j) {
  std::string rows;
  for (const char* ev : {"los", "nmac"}) {
    const auto& e = j[ev];
    rows += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{:.3e} [{:.3e}, {:.3e}]</td><td>{:.3e} [{:.3e}, {:.3e}]</td></tr>\n",
        std::string(ev) == "los" ? "LOS pairs" : fmt::format("NMAC (&lt; {} nm)", double(j["nmac_nm"])),
        int64_t(e["count"]), double(e["per_flight"]), double(e["per_flight_95"][0]), double(e["per_flight_95"][1]),
        double(e["per_flight_hour"]), double(e["per_flight_hour_95"][0]), double(e["per_flight_hour_95"][1]));
  }
  std::string bars;
  const auto& pairs = j["closest_approach_histogram"]["pairs"];
  int64_t top = 1;
  for (const auto& v : pairs) top = std::max<int64_t>(top, v.get<int64_t>());
  double bin = j["closest_approach_histogram"]["bin_nm"];
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    double h = 120.0 * std::log1p(double(pairs[k].get<int64_t>())) / std::log1p(double(top));
    bars += fmt::format(
        "<rect x='{}' y='{:.1f}' width='9' height='{:.1f}' fill='#1f77b4'><title>{:.2f}-{:.2f} nm: {} "
        "pairs</title></rect>",
        10 * k, 130 - h, h, bin * k, bin * (k + 1), pairs[k].get<int64_t>());
  }
  std::string worst;
  for (const auto& w : j["worst"]) {
    worst += fmt::format(
        "<tr><td>{:.3f}</td><td>{:.0f}</td><td>{}</td><td>{}</td><td>{}, {}</td><td><code>{}</code></td></tr>\n",
        double(w["closest_nm"]), double(w["t_s"]), int(w["instance"]), int(w["episode"]), int(w["aircraft"][0]),
        int(w["aircraft"][1]), std::string(w["render"]));
  }
  return fmt::format(
      R"(<!doctype html><html><head><meta charset="utf-8"><title>airlane safety: {0} on {1}</title>
<style>body{{font:14px sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px}}</style></head>
<body><h1>{0} on {1}</h1><p>{2} episodes{3}, {4} flights, {5:.0f} flight hours, seed {6}, world: {7}</p>
<table><tr><th>event</th><th>count</th><th>per flight [95 % CI]</th><th>per flight hour [95 % CI]</th></tr>
{8}</table><p>aircraft conflicted: {9}; shield interventions: {10} ({11:.3e} of decisions)</p>
<h2>Closest approach of every pair within {12} nm (log scale; bins of {13} nm)</h2>
<svg width="{14}" height="140">{15}</svg>
<h2>Worst encounters</h2><p>Each row's command writes that episode as an HTML replay.</p>
<table><tr><th>closest [nm]</th><th>t [s]</th><th>instance</th><th>episode</th><th>aircraft</th><th>replay</th></tr>
{16}</table></body></html>
)",
      std::string(j["controller"]), std::string(j["scenario"]), int64_t(j["episodes"]),
      bool(j["complete"]) ? "" : " (stopped early: a partial tally)", int64_t(j["flights"]), double(j["flight_hours"]),
      uint64_t(j["seed"]), std::string(j["world"]), rows, int64_t(j["conflicted"]), int64_t(j["shield_interventions"]),
      double(j["shield_intervention_rate"]), bin * core::kWatchBins, bin, 10 * pairs.size(), bars, worst);
}

}  // namespace

void add_safety(CLI::App& app) {
  struct Opts {
    std::string scenario = "case1", policy, baseline, out, uncertainty, precision = "fp32", shield;
    int64_t episodes = 0;
    int threads = 0, worst = 20, envs = 2048;
    uint64_t seed = 2024;
    double nmac_nm = 1.0;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("safety",
                               "many episodes in constant memory: LOS and NMAC rates per flight and per "
                               "flight hour with exact 95 % intervals, closest approaches, the worst encounters");
  c->add_option("--scenario", o->scenario, "built-in name or scenario file")->capture_default_str();
  auto* pol = c->add_option("--policy", o->policy, "checkpoint or exported .safetensors file");
  c->add_option("--baseline", o->baseline, "rule | hold")->check(CLI::IsMember({"rule", "hold"}))->excludes(pol);
  c->add_option("--episodes", o->episodes, "episodes in all (up to 2^40)")->required();
  c->add_option("--seed", o->seed, "episodes are instance i's episodes 0, 1, ... of this seed")->capture_default_str();
  c->add_option("--envs", o->envs, "sector instances in the batch (memory stays this batch's)")->capture_default_str();
  c->add_option("--threads", o->threads);
  c->add_option("--nmac-nm", o->nmac_nm, "an NMAC-like event: a pair closer than this [nm]")->capture_default_str();
  c->add_option("--worst", o->worst, "the closest encounters kept, with how to replay each")->capture_default_str();
  c->add_option("--precision", o->precision, "the network's products: fp32 | bf16 | eigen")
      ->check(CLI::IsMember({"fp32", "bf16", "eigen"}))
      ->capture_default_str();
  add_uncertainty_option(c, o->uncertainty);
  add_shield_option(c, o->shield);
  c->add_flag("--json", o->json, "print the tally as JSON");
  c->add_option("-o,--out", o->out, "write the figures as an HTML page (.html) or JSON (.json)");
  c->callback([o] {
    core::spread_threads(o->threads);  // core/threads.hpp: a busy machine
    if (o->episodes < 1 || o->episodes > (int64_t(1) << 40)) {
      throw core::InputError(fmt::format("--episodes: expected 1 to 2^40, got {}", o->episodes));
    }
    if (o->worst < 0) throw core::InputError(fmt::format("--worst: expected 0 or more, got {}", o->worst));
    if (o->envs < 1 || o->envs > (1 << 20))
      throw core::InputError(fmt::format("--envs: expected 1 to 2^20, got {}", o->envs));
    core::Scenario sc = in_world(core::load_scenario(o->scenario), o->uncertainty);
    if (!(o->nmac_nm >= 0) || o->nmac_nm > sc.separation_nm) {
      throw core::InputError(
          fmt::format("--nmac-nm: expected 0 to the separation minimum ({} nm), got {}", sc.separation_nm, o->nmac_nm));
    }
    std::string name = !o->policy.empty() ? o->policy : (o->baseline.empty() ? "rule" : o->baseline);
    auto [sec, ctl] = make_flight(name, sc, true, o->seed,
                                  train::runnable(train::parse_net_impl(o->precision, "--precision")), o->shield);
    if (!o->shield.empty()) name += " + shield " + o->shield;
    sec.watch_nm = sec.scenario.separation_nm + 2.0;  // pairs within the separation + 2 nm are watched
    sec.nmac_nm = o->nmac_nm;
    // instance g flies its episodes 0, 1, ... until its quota; the quotas sum to --episodes. Under
    // mpirun each rank flies its block of the instances (their draws are keyed by g, so the episodes
    // are those of one process) and the tallies are summed
    const train::Comm& comm = train::Comm::world();
    const int envs = int(std::min<int64_t>(o->episodes, o->envs));
    const int lo = train::block_lo(envs, comm.size(), comm.rank()),
              n = train::block_lo(envs, comm.size(), comm.rank() + 1) - lo;
    std::vector<int64_t> quota(static_cast<std::size_t>(n)), done(static_cast<std::size_t>(n), 0);
    int64_t mine = 0;
    for (int e = 0; e < n; ++e) mine += quota[e] = o->episodes / envs + (lo + e < o->episodes % envs ? 1 : 0);
    Tally t;
    core::StopSignals signals;
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    core::BatchState b;
    if (n > 0) {
      kernels::init_batch(b, sec, n, o->seed, lo);
      kernels::observe_all(b, sec, kernels::Impl::kSimd);
    }
    core::AlignedVec<int32_t> actions(std::max(b.n_lanes(), std::size_t(1)), 1);
    double last_print = 0;
    int64_t steps = 0;
    // every rank steps until every rank's quotas are flown, as one process would (an instance past
    // its quota keeps flying until the last one ends: the shield's counts include those decisions)
    while (comm.max(t.episodes < mine ? 1 : 0) && !comm.max(core::StopSignals::caught())) {
      if (n > 0) {
        ctl->act(b, sec, actions.data());
        kernels::step(b, sec, actions.data(), kernels::Impl::kSimd, o->threads);
      }
      ++steps;
      for (int e = 0; e < n; ++e) {
        if (!b.episode_done[e] || done[e] >= quota[e]) continue;
        add_episode(t, b, e, o->worst);
        done[e]++;
      }
      if (comm.root() && elapsed() - last_print >= 2.0) {  // rank 0's block stands for every rank's
        last_print = elapsed();
        double rate = double(t.episodes) / last_print;
        std::fprintf(stderr, "\r  %lld / %lld episodes (%.1f %%), %.0f episodes/s%s, ETA %s   ", (long long)t.episodes,
                     (long long)mine, 100.0 * double(t.episodes) / double(mine), rate,
                     comm.size() > 1 ? " on rank 0" : "",
                     rate > 0 ? clock(double(mine - t.episodes) / rate).c_str() : "?");
      }
      if (steps > 200000L * (o->episodes / envs + 1)) throw std::runtime_error("safety: episodes did not end");
    }
    if (last_print > 0) std::fprintf(stderr, "\n");
    const int sig = int(comm.max(core::StopSignals::caught()));
    if (auto* sh = shield_of(ctl.get())) {  // over every decision flown (the last episodes' overrun included)
      t.decisions = sh->decisions();
      t.interventions = sh->interventions();
    }
    t = merge_ranks(t, comm, o->worst);
    const bool complete = t.episodes >= o->episodes;
    // what `airlane render` needs to fly the same controller in the same world
    std::string flags = !o->policy.empty() ? " --policy " + o->policy
                                           : " --baseline " + (o->baseline.empty() ? std::string("rule") : o->baseline);
    if (!o->shield.empty()) flags += " --shield " + o->shield;
    if (!o->uncertainty.empty()) flags += " --uncertainty '" + o->uncertainty + "'";
    nlohmann::json j =
        to_json(t, name, o->scenario, flags, sec.scenario, o->seed, o->nmac_nm, sec.watch_nm, complete, elapsed());
    if (!o->out.empty()) {
      bool as_json = o->out.size() >= 5 && o->out.compare(o->out.size() - 5, 5, ".json") == 0;
      write_output(o->out, as_json ? j.dump(2) + "\n" : html_page(j));
    }
    if (o->json) {
      fmt::print("{}\n", j.dump(2));
    } else {
      fmt::print("{} on {}: {} episodes{}, {} flights, {:.0f} flight hours, seed {}, world: {}\n", name,
                 sec.scenario.name, t.episodes, complete ? "" : " (stopped: partial tally)", t.flights,
                 t.flight_s / 3600.0, o->seed, world_name(sec.scenario));
      for (const char* ev : {"los", "nmac"}) {
        const auto& e = j[ev];
        fmt::print("  {:<16} {:>9}   per flight {:.3e} [{:.3e}, {:.3e}]   per flight hour {:.3e} [{:.3e}, {:.3e}]\n",
                   std::string(ev) == "los" ? "LOS pairs" : fmt::format("NMAC < {} nm", o->nmac_nm),
                   int64_t(e["count"]), double(e["per_flight"]), double(e["per_flight_95"][0]),
                   double(e["per_flight_95"][1]), double(e["per_flight_hour"]), double(e["per_flight_hour_95"][0]),
                   double(e["per_flight_hour_95"][1]));
      }
      fmt::print("  aircraft conflicted {}; goals {} of {} flights; {:.0f} episodes/s\n", t.conflicted, t.goals,
                 t.flights, double(j["episodes_per_s"]));
      for (std::size_t k = 0; k < std::min<std::size_t>(t.worst.size(), 5); ++k) {
        fmt::print("  worst {}: {:.3f} nm at t {:.0f} s: {}\n", k + 1, t.worst[k].d_nm, t.worst[k].t_s,
                   std::string(j["worst"][k]["render"]));
      }
      if (!o->out.empty()) fmt::print("wrote {}\n", o->out);
    }
    if (sig) g_exit_code = core::stop_exit_code(sig);
  });
}

}  // namespace airlane::tools
