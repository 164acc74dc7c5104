// Human- and tool-readable output of a search: JSON reports, numbered traces, message sequence
// charts (self-contained HTML with SVG), and replay files that re-execute a trace step by step
// (roleswap-check --replay; the fuzzer and the simulator load the same format).
#pragma once

#include <nlohmann/json.hpp>

#include <deque>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "roleswap/model/checker.hpp"
#include "roleswap/model/config_limits.hpp"

namespace roleswap::model {

using json = nlohmann::json;

inline std::string attempt_text(const Attempt& a) {
  if (!a.valid()) return "-";
  return std::to_string(a.seq) + "." + std::to_string(a.incarnation) + "@" + std::to_string(a.initiator);
}
inline std::string role_text(RoleId r) { return r == kNoRole ? "-" : std::to_string(r); }
inline std::string assignment_text(const Assignment& a, std::size_t n) {
  std::string s = "[";
  for (std::size_t i = 0; i < n; ++i) s += (i ? " " : "") + role_text(a[i]);
  return s + "]";
}
inline std::string message_text(const Message& m, std::size_t n) {
  std::string s = std::string(to_string(m.type)) + "(" + attempt_text(m.attempt);
  if (m.type == MsgType::ack_lock) s += " role " + role_text(m.role);
  if (m.type == MsgType::swap) s += " plan " + assignment_text(m.plan, n);
  if (m.type == MsgType::nack) s += std::string(m.detail == 2 ? " stale" : " busy") + " hint " + std::to_string(m.hint_seq);
  if ((m.type == MsgType::commit || m.type == MsgType::abort) && m.detail) s += " ack?";
  return s + ") " + std::to_string(m.from) + "->" + std::to_string(m.to);
}

inline json attempt_json(const Attempt& a) {
  return {{"seq", a.seq}, {"incarnation", a.incarnation}, {"initiator", a.initiator}};
}
inline json message_json(const Message& m, std::size_t n, std::uint8_t age = 0) {
  json j = {{"type", to_string(m.type)},   {"from", m.from},     {"to", m.to},
            {"attempt", attempt_json(m.attempt)}, {"sender_incarnation", m.sender_incarnation},
            {"role", m.role},              {"detail", m.detail}, {"hint_seq", m.hint_seq}};
  json plan = json::array();
  for (std::size_t i = 0; i < n; ++i) plan.push_back(m.plan[i]);
  j["plan"] = plan;
  if (age) j["age"] = age;
  return j;
}
inline json assignment_json(const Assignment& a, std::size_t n) {
  json j = json::array();
  for (std::size_t i = 0; i < n; ++i) j.push_back(a[i]);
  return j;
}

/// A step as the replay file and the JSON report name it (by content, not by index).
template <class NodeT>
json action_json(const Cluster<NodeT>& c, const World& before, const Action& a) {
  json j = {{"kind", to_string(a.kind)}};
  switch (a.kind) {
    case ActionKind::deliver:
    case ActionKind::drop:
    case ActionKind::duplicate:
      j["message"] = message_json(before.net[a.arg].msg, c.robots(), before.net[a.arg].age);
      break;
    case ActionKind::initiate:
      j["robot"] = a.robot;
      j["proposal"] = assignment_json(c.proposals()[a.arg], c.robots());
      break;
    case ActionKind::timer:
    case ActionKind::crash:
    case ActionKind::partition: j["robot"] = a.robot; break;
    case ActionKind::advance: break;
  }
  if (a.wide) j["wide"] = true;  // the explorer's representative with a wider Lamport gap (Cluster::step)
  return j;
}

inline MsgType msg_type_from(const std::string& s) {
  for (std::uint8_t t = 1; t < kMsgTypeCount; ++t)
    if (s == to_string(static_cast<MsgType>(t))) return static_cast<MsgType>(t);
  throw std::invalid_argument("unknown message type '" + s + "'");
}

/// Finds the enabled action a replay step names, in `w`; throws if none matches.
template <class NodeT>
Action match_action(const Cluster<NodeT>& c, const World& w, const json& j) {
  const std::string kind = j.at("kind").get<std::string>();
  std::optional<Action> found;
  const bool wide = j.value("wide", false);
  c.for_each_action(w, [&](const Action& a) {
    if (found || kind != to_string(a.kind) || a.wide != wide) return;
    switch (a.kind) {
      case ActionKind::deliver:
      case ActionKind::drop:
      case ActionKind::duplicate: {
        const json& mj = j.at("message");
        const InFlight& f = w.net[a.arg];
        const Message& m = f.msg;
        if (msg_type_from(mj.at("type").get<std::string>()) != m.type) return;
        if (mj.at("from").get<int>() != m.from || mj.at("to").get<int>() != m.to) return;
        const json& at = mj.at("attempt");
        if (at.at("seq").get<std::uint32_t>() != m.attempt.seq ||
            at.at("incarnation").get<int>() != m.attempt.incarnation || at.at("initiator").get<int>() != m.attempt.initiator)
          return;
        if (mj.value("role", static_cast<int>(kNoRole)) != m.role || mj.value("detail", 0) != m.detail) return;
        if (mj.value("hint_seq", 0u) != m.hint_seq || mj.value("sender_incarnation", 0) != m.sender_incarnation) return;
        if (mj.value("age", 0) != f.age) return;
        if (mj.contains("plan"))
          for (std::size_t i = 0; i < c.robots(); ++i)
            if (mj["plan"].at(i).get<int>() != m.plan[i]) return;
        found = a;
        return;
      }
      case ActionKind::initiate: {
        if (j.at("robot").get<int>() != a.robot) return;
        const Assignment& p = c.proposals()[a.arg];
        for (std::size_t i = 0; i < c.robots(); ++i)
          if (j.at("proposal").at(i).get<int>() != p[i]) return;
        found = a;
        return;
      }
      case ActionKind::timer:
      case ActionKind::crash:
      case ActionKind::partition:
        if (j.at("robot").get<int>() == a.robot) found = a;
        return;
      case ActionKind::advance: found = a; return;
    }
  });
  if (!found) throw std::runtime_error("replay: step " + j.dump() + " is not enabled here");
  return *found;
}

/// A trace: the worlds, actions and effects along a path, ready to print.
template <class NodeT>
struct Trace {
  typename Checker<NodeT>::Replayed run;
  std::size_t cycle_start = SIZE_MAX;
};

template <class NodeT>
Trace<NodeT> make_trace(const Cluster<NodeT>& c, const Path& p) {
  Trace<NodeT> t{Checker<NodeT>::replay(c, p), p.cycle_start};
  return t;
}

inline std::string effects_text(const StepEffects& e, std::size_t n) {
  std::string s;
  for (const Message& m : e.out.messages) s += "\n        sends " + message_text(m, n);
  for (const Event& ev : e.out.events) {
    s += "\n        event " + std::string(to_string(ev.kind));
    if (ev.kind == EventKind::role_taken || ev.kind == EventKind::role_released) s += " role " + role_text(ev.role);
    if (ev.kind == EventKind::message_rejected) s += " " + std::string(to_string(static_cast<Reject>(ev.detail)));
  }
  if (e.out.persist) s += "\n        persists its durable state";
  if (e.stale) s += e.stale_acted ? "\n        !! stale message ACTED UPON (S3)" : "\n        (stale message, refused)";
  return s;
}

inline std::string world_summary(const World& w) {
  std::string s = "roles";
  for (RobotId r = 0; r < w.robots; ++r) s += " " + std::to_string(r) + ":" + role_text(w.node[r].role);
  s += " | phases";
  for (RobotId r = 0; r < w.robots; ++r) s += " " + std::string(to_string(w.node[r].phase)) + (w.node[r].deadline != kNever ? "*" : "");
  s += " | in flight " + std::to_string(w.in_flight());
  return s;
}

template <class NodeT>
std::string step_text(const Cluster<NodeT>& c, const World& before, const Action& a, const StepEffects& e) {
  if (a.wide) {
    Action narrow = a;
    narrow.wide = false;
    return step_text(c, before, narrow, e) + " [wide: its new Lamport value lies 2 or more below the next]";
  }
  const std::size_t n = c.robots();
  switch (a.kind) {
    case ActionKind::deliver: return "robot " + std::to_string(e.message.to) + " receives " + message_text(e.message, n);
    case ActionKind::drop: return "network LOSES " + message_text(e.message, n);
    case ActionKind::duplicate: return "network DUPLICATES " + message_text(e.message, n);
    case ActionKind::timer:
      return "robot " + std::to_string(a.robot) + "'s timer fires (" + to_string(before.node[a.robot].phase) + ")";
    case ActionKind::initiate:
      return "robot " + std::to_string(a.robot) + " initiates a swap to " + assignment_text(c.proposals()[a.arg], n);
    case ActionKind::crash: return "robot " + std::to_string(a.robot) + " CRASHES and restarts";
    case ActionKind::partition:
      return "robot " + std::to_string(a.robot) + " is PARTITIONED: " + std::to_string(e.dropped) + " messages lost";
    case ActionKind::advance: return "one time quantum passes";
  }
  return "?";
}

template <class NodeT>
std::string trace_text(const Cluster<NodeT>& c, const Trace<NodeT>& t) {
  std::ostringstream o;
  o << "   0. initial  " << world_summary(t.run.worlds[0]) << "\n";
  for (std::size_t k = 0; k < t.run.actions.size(); ++k) {
    if (k == t.cycle_start) o << "   -- the cycle: from here the run repeats forever --\n";
    o << "  " << (k + 1 < 10 ? " " : "") << k + 1 << ". " << step_text(c, t.run.worlds[k], t.run.actions[k], t.run.effects[k])
      << effects_text(t.run.effects[k], c.robots()) << "\n        " << world_summary(t.run.worlds[k + 1]) << "\n";
  }
  return o.str();
}

template <class NodeT>
json trace_json(const Cluster<NodeT>& c, const Trace<NodeT>& t) {
  json steps = json::array();
  for (std::size_t k = 0; k < t.run.actions.size(); ++k) {
    json j = action_json(c, t.run.worlds[k], t.run.actions[k]);
    j["step"] = k + 1;
    j["text"] = step_text(c, t.run.worlds[k], t.run.actions[k], t.run.effects[k]);
    json sent = json::array();
    for (const Message& m : t.run.effects[k].out.messages) sent.push_back(message_text(m, c.robots()));
    j["sends"] = sent;
    json roles = json::array();
    for (RobotId r = 0; r < c.robots(); ++r) roles.push_back(t.run.worlds[k + 1].node[r].role);
    j["roles_after"] = roles;
    if (t.run.effects[k].stale_acted) j["stale_acted"] = true;
    steps.push_back(j);
  }
  return steps;
}

// ---- message sequence chart ------------------------------------------------------------------------

inline std::string html_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '<') o += "&lt;";
    else if (ch == '>') o += "&gt;";
    else if (ch == '&') o += "&amp;";
    else o += ch;
  }
  return o;
}

/// One SVG message sequence chart for a trace: a lifeline per robot, an arrow per delivered message
/// (from the step that sent it), a cross per lost one, the roles held after every step on the right.
template <class NodeT>
std::string msc_svg(const Cluster<NodeT>& c, const Trace<NodeT>& t, const std::string& title) {
  const std::size_t n = c.robots();
  const int col = 150, top = 60, row = 26, left = 40;
  const auto steps = t.run.actions.size();
  const int width = left + static_cast<int>(n) * col + 260;
  const int height = top + static_cast<int>(steps + 2) * row;
  auto x = [&](std::size_t r) { return left + static_cast<int>(r) * col + col / 2; };
  auto y = [&](std::size_t k) { return top + static_cast<int>(k) * row; };
  std::ostringstream o;
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height
    << "' font-family='monospace' font-size='11'>\n<text x='10' y='20' font-size='14'>" << html_escape(title) << "</text>\n";
  for (std::size_t r = 0; r < n; ++r) {
    o << "<text x='" << x(r) - 20 << "' y='" << top - 20 << "' font-weight='bold'>robot " << r << "</text>\n";
    o << "<line x1='" << x(r) << "' y1='" << top - 10 << "' x2='" << x(r) << "' y2='" << height - 10
      << "' stroke='#888' stroke-dasharray='4 3'/>\n";
  }
  // Where each in-flight copy was sent from: message text -> queue of (step) rows.
  std::map<std::string, std::deque<std::size_t>> sent_at;
  for (std::size_t k = 0; k < steps; ++k) {
    const Action& a = t.run.actions[k];
    const StepEffects& e = t.run.effects[k];
    const int yk = y(k + 1);
    if (k == t.cycle_start)
      o << "<line x1='" << left << "' y1='" << yk - row / 2 << "' x2='" << width - 10 << "' y2='" << yk - row / 2
        << "' stroke='orange'/><text x='" << left << "' y='" << yk - row / 2 - 2 << "' fill='orange'>cycle repeats from here</text>\n";
    const std::string key = message_text(e.message, n);
    auto origin = [&]() -> std::size_t {
      auto& q = sent_at[key];
      if (q.empty()) return k;
      const std::size_t s = q.front();
      return s;
    };
    switch (a.kind) {
      case ActionKind::deliver: {
        const std::size_t s = origin();
        if (!sent_at[key].empty()) sent_at[key].pop_front();
        const std::string colour = e.stale_acted ? "red" : "black";
        o << "<line x1='" << x(e.message.from) << "' y1='" << y(s + 1) << "' x2='" << x(e.message.to) << "' y2='" << yk
          << "' stroke='" << colour << "' marker-end='url(#arrow)'/>\n";
        o << "<text x='" << (x(e.message.from) + x(e.message.to)) / 2 - 40 << "' y='" << (y(s + 1) + yk) / 2 - 3
          << "' fill='" << colour << "'>" << k + 1 << ": " << html_escape(message_text(e.message, n).substr(0, message_text(e.message, n).find(')') + 1)) << "</text>\n";
        break;
      }
      case ActionKind::drop: {
        const std::size_t s = origin();
        if (!sent_at[key].empty()) sent_at[key].pop_front();
        const int mx = (x(e.message.from) + x(e.message.to)) / 2;
        o << "<line x1='" << x(e.message.from) << "' y1='" << y(s + 1) << "' x2='" << mx << "' y2='" << yk
          << "' stroke='red' stroke-dasharray='3 2'/><text x='" << mx - 4 << "' y='" << yk + 4
          << "' fill='red' font-size='14'>&#x2717;</text><text x='" << mx + 8 << "' y='" << yk << "' fill='red'>" << k + 1
          << ": lost " << to_string(e.message.type) << "</text>\n";
        break;
      }
      case ActionKind::duplicate: {
        const std::size_t s = origin();
        sent_at[key].push_back(s);
        o << "<text x='" << x(e.message.from) + 6 << "' y='" << yk << "' fill='purple'>" << k + 1 << ": duplicated "
          << to_string(e.message.type) << "-&gt;" << int{e.message.to} << "</text>\n";
        break;
      }
      case ActionKind::timer:
        o << "<circle cx='" << x(a.robot) << "' cy='" << yk << "' r='5' fill='none' stroke='blue'/><text x='" << x(a.robot) + 8
          << "' y='" << yk + 4 << "' fill='blue'>" << k + 1 << ": timer</text>\n";
        break;
      case ActionKind::initiate:
        o << "<rect x='" << x(a.robot) - 6 << "' y='" << yk - 6 << "' width='12' height='12' fill='green'/><text x='"
          << x(a.robot) + 8 << "' y='" << yk + 4 << "' fill='green'>" << k + 1 << ": initiate "
          << assignment_text(c.proposals()[a.arg], n) << "</text>\n";
        break;
      case ActionKind::crash:
      case ActionKind::partition:
        o << "<text x='" << x(a.robot) - 6 << "' y='" << yk + 5 << "' fill='red' font-size='16'>&#x2620;</text><text x='"
          << x(a.robot) + 10 << "' y='" << yk + 4 << "' fill='red'>" << k + 1 << ": " << to_string(a.kind) << "</text>\n";
        break;
      case ActionKind::advance:
        o << "<text x='" << left << "' y='" << yk + 4 << "' fill='gray'>" << k + 1 << ": time passes</text>\n";
        break;
    }
    for (const Message& m : e.out.messages) sent_at[message_text(m, n)].push_back(k);
    std::string roles = "roles";
    for (RobotId r = 0; r < n; ++r) roles += " " + role_text(t.run.worlds[k + 1].node[r].role);
    const bool bad = !exclusive_roles(c.team(), t.run.worlds[k + 1]);
    o << "<text x='" << left + static_cast<int>(n) * col + 10 << "' y='" << yk + 4 << "' fill='" << (bad ? "red" : "black")
      << "'>" << roles << (bad ? "  (S1 broken)" : "") << "</text>\n";
  }
  o << "<defs><marker id='arrow' markerWidth='8' markerHeight='8' refX='8' refY='4' orient='auto'>"
       "<path d='M0,0 L8,4 L0,8 z'/></marker></defs>\n</svg>\n";
  return o.str();
}

// ---- configuration <-> JSON ----------------------------------------------------------------------------

inline std::string variant_cli_name(Variant v) { return to_string(v); }
inline Variant variant_from(const std::string& s) {
  if (s == "hardened") return Variant::hardened;
  if (s == "paper-resend" || s == "paper_resend") return Variant::paper_resend;
  if (s == "paper-rollback" || s == "paper_rollback") return Variant::paper_rollback;
  throw std::invalid_argument("unknown variant '" + s + "' (hardened, paper-resend, paper-rollback)");
}
inline TimingModel timing_from(const std::string& s) {
  if (s == "async") return TimingModel::async;
  if (s == "ordered-timers" || s == "ordered_timers") return TimingModel::ordered_timers;
  if (s == "bounded") return TimingModel::bounded;
  throw std::invalid_argument("unknown timing model '" + s + "' (async, ordered-timers, bounded)");
}

/// The spec as JSON (the "config" of reports and replay files; loadable by spec_from_json).
inline json spec_json(const ClusterSpec& s) {
  const TeamConfig& t = s.team;
  const Bounds& b = s.bounds;
  json pins = json::object();
  for (std::size_t role = 0; role < t.roles; ++role)
    if (t.pinned_robot[role] != kNoRobot) pins[std::to_string(role)] = t.pinned_robot[role];
  json initiators = json::array();
  for (RobotId r = 0; r < t.robots; ++r)
    if ((b.initiators >> r) & 1u) initiators.push_back(r);
  json proposals = json::array();
  for (const Assignment& a : s.proposals) proposals.push_back(assignment_json(a, t.robots));
  return {{"variant", to_string(t.variant)},
          {"robots", t.robots},
          {"roles", t.roles},
          {"pinned", pins},
          {"initial", assignment_json(t.initial, t.robots)},
          {"initiators", initiators},
          {"attempts", b.attempts},
          {"drop", b.drops},
          {"dup", b.dups},
          {"crash", b.crashes},
          {"partitions", b.partitions},
          {"fifo", b.fifo},
          {"timing", to_string(b.timing)},
          {"channel_capacity", b.channel_capacity},
          {"quantum_us", b.quantum_us},
          {"max_delay", b.max_delay},
          {"drift", b.drift},
          {"symmetry", s.symmetry},
          {"auto_repair", t.timing.auto_repair},
          {"timeouts",
           {{"ack_timeout_us", t.timing.ack_timeout_us},
            {"lock_timeout_us", t.timing.lock_timeout_us},
            {"max_resends", t.timing.max_resends},
            {"backoff_min_us", t.timing.backoff_min_us},
            {"backoff_max_us", t.timing.backoff_max_us},
            {"lock_retries", t.timing.lock_retries},
            {"max_repairs", t.timing.max_repairs},
            {"repair_delay_us", t.timing.repair_delay_us}}},
          {"proposals", proposals}};
}

/// Field `f.field` of `j` checked against its entry of kFieldLimits (the error names the field);
/// `fallback` when `j` lacks it.
template <class T>
T narrow_field(const json& j, const FieldLimit& f, T fallback) {
  const std::string key(f.field);
  if (!j.contains(key)) return fallback;
  return narrow_checked<T>(j.at(key).get<long>(), f, "'" + key + "'");
}

/// A spec from a JSON object of the spec_json shape; absent fields keep `base`'s values.
inline ClusterSpec spec_from_json(const json& j, ClusterSpec base = {}) {
  ClusterSpec s = base;
  TeamConfig& t = s.team;
  Bounds& b = s.bounds;
  if (j.contains("variant")) t.variant = variant_from(j["variant"].get<std::string>());
  if (j.contains("robots")) {
    t.robots = narrow_field<std::uint8_t>(j, field_limit("robots"), t.robots);
    t.roles = t.robots;
    t.initial = TeamConfig::identity_assignment(t.robots);
  }
  if (j.contains("roles")) {
    t.roles = narrow_field<std::uint8_t>(j, roles_limit(t.robots), t.robots);
    t.initial = TeamConfig::identity_assignment(t.roles);
  }
  if (j.contains("pinned")) {
    t.pinned_robot = TeamConfig::filled(kNoRobot);
    for (const auto& [role, robot] : j["pinned"].items()) {
      // The same limits and wording as roleswap-check --pinned R=I.
      long r = -1;
      std::size_t used = 0;
      try {
        r = std::stol(role, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != role.size()) throw std::invalid_argument("'pinned': role '" + role + "' is not a number");
      check_range(r, 0, t.roles - 1, "'pinned' role");
      const long i = check_range(robot.get<long>(), 0, t.robots - 1, "'pinned' robot");
      t.pinned_robot[static_cast<std::size_t>(r)] = static_cast<RobotId>(i);
    }
  }
  if (j.contains("initial")) {
    t.initial = Assignment{};
    const auto& a = j["initial"];
    if (a.size() != t.robots) throw std::invalid_argument("'initial' must list one role per robot");
    for (std::size_t i = 0; i < a.size(); ++i) t.initial[i] = a[i].get<RoleId>();
  }
  if (j.contains("initiators")) {
    b.initiators = 0;
    for (const auto& v : j["initiators"]) {
      const long r = check_range(v.get<long>(), 0, t.robots - 1, "'initiators'");  // as --initiators
      b.initiators |= 1u << r;
    }
  }
  b.attempts = narrow_field<std::uint8_t>(j, field_limit("attempts"), b.attempts);
  b.drops = narrow_field<std::uint8_t>(j, field_limit("drop"), b.drops);
  b.dups = narrow_field<std::uint8_t>(j, field_limit("dup"), b.dups);
  b.crashes = narrow_field<std::uint8_t>(j, field_limit("crash"), b.crashes);
  b.partitions = narrow_field<std::uint8_t>(j, field_limit("partitions"), b.partitions);
  if (j.contains("fifo")) b.fifo = j["fifo"].get<bool>();
  if (j.contains("timing")) b.timing = timing_from(j["timing"].get<std::string>());
  b.channel_capacity = narrow_field<std::uint8_t>(j, field_limit("channel_capacity"), b.channel_capacity);
  b.quantum_us = narrow_field<TimeUs>(j, field_limit("quantum_us"), b.quantum_us);
  b.max_delay = narrow_field<std::uint8_t>(j, field_limit("max_delay"), b.max_delay);
  b.drift = narrow_field<std::uint8_t>(j, field_limit("drift"), b.drift);
  if (j.contains("symmetry")) s.symmetry = j["symmetry"].get<bool>();
  if (j.contains("auto_repair")) t.timing.auto_repair = j["auto_repair"].get<bool>();
  if (j.contains("timeouts")) {
    const json& tj = j["timeouts"];
    Timing& tm = t.timing;
    tm.ack_timeout_us = narrow_field<TimeUs>(tj, field_limit("ack_timeout_us"), tm.ack_timeout_us);
    tm.lock_timeout_us = narrow_field<TimeUs>(tj, field_limit("lock_timeout_us"), tm.lock_timeout_us);
    tm.max_resends = narrow_field<std::uint8_t>(tj, field_limit("max_resends"), tm.max_resends);
    tm.backoff_min_us = narrow_field<TimeUs>(tj, field_limit("backoff_min_us"), tm.backoff_min_us);
    tm.backoff_max_us = narrow_field<TimeUs>(tj, field_limit("backoff_max_us"), tm.backoff_max_us);
    tm.lock_retries = narrow_field<std::uint8_t>(tj, field_limit("lock_retries"), tm.lock_retries);
    tm.max_repairs = narrow_field<std::uint8_t>(tj, field_limit("max_repairs"), tm.max_repairs);
    tm.repair_delay_us = narrow_field<TimeUs>(tj, field_limit("repair_delay_us"), tm.repair_delay_us);
  }
  if (j.contains("proposals")) {
    s.proposals.clear();
    for (const auto& pj : j["proposals"]) {
      if (pj.size() != t.robots) throw std::invalid_argument("a proposal must list one role per robot");
      Assignment a;
      for (std::size_t i = 0; i < pj.size(); ++i) a[i] = pj[i].get<RoleId>();
      s.proposals.push_back(a);
    }
  }
  return s;
}

/// The replay file of one violation: the configuration and the steps, by content.
template <class NodeT>
json replay_json(const Cluster<NodeT>& c, const Trace<NodeT>& t, Property p) {
  json steps = json::array();
  for (std::size_t k = 0; k < t.run.actions.size(); ++k) steps.push_back(action_json(c, t.run.worlds[k], t.run.actions[k]));
  json j = {{"format", "roleswap-replay/1"}, {"property", to_string(p)}, {"config", spec_json(c.spec())}, {"steps", steps}};
  if (t.cycle_start != SIZE_MAX) j["cycle_start"] = t.cycle_start;
  return j;
}

/// What re-executing a replay file showed.
struct ReplayOutcome {
  std::vector<std::pair<Property, std::size_t>> violations;  ///< property, step (0 = initial state)
  bool lasso_closed = false;  ///< the steps after cycle_start return to the state they started from
  std::size_t steps = 0;
  std::string text;           ///< the numbered trace
  bool has(Property p) const {
    for (const auto& v : violations)
      if (v.first == p) return true;
    return false;
  }
};

/// Re-executes a replay file's steps on a cluster built from its config, checking the safety
/// properties at every step, deadlock at the end, and the lasso closure for liveness traces.
template <class NodeT = Node>
ReplayOutcome run_replay(const json& file) {
  if (file.value("format", std::string{}) != "roleswap-replay/1") throw std::invalid_argument("not a roleswap-replay/1 file");
  const Cluster<NodeT> c(spec_from_json(file.at("config")));
  ReplayOutcome out;
  World w = c.initial();
  Path path;
  std::vector<World> worlds{w};
  auto note = [&](Property p, std::size_t step) {
    if (!out.has(p)) out.violations.push_back({p, step});
  };
  if (!exclusive_roles(c.team(), w)) note(Property::S1, 0);
  for (const json& sj : file.at("steps")) {
    const Action a = match_action(c, w, sj);
    std::uint16_t index = 0, k = 0;
    c.for_each_action(w, [&](const Action& b) {
      if (b.kind == a.kind && b.robot == a.robot && b.arg == a.arg && b.wide == a.wide) index = k;
      ++k;
    });
    path.steps.push_back(index);
    StepEffects eff;
    World next;
    next.assign(w);
    if (c.apply(next, a, eff) != StepStatus::ok) throw std::runtime_error("replay: a step waits on a full link");
    ++out.steps;
    if (eff.stale_acted) note(Property::S3, out.steps);
    if (!exclusive_roles(c.team(), next)) note(Property::S1, out.steps);
    if (!valid_when_quiet(c, next)) note(Property::S2, out.steps);
    w.assign(next);
    worlds.push_back(next);
  }
  // Deadlock at the end: busy, and no protocol step possible.
  bool protocol_step = false;
  c.for_each_action(w, [&](const Action& a) {
    if (!a.is_protocol_step() || protocol_step) return;
    World next;
    next.assign(w);
    StepEffects eff;
    if (c.apply(next, a, eff) == StepStatus::ok) protocol_step = true;
  });
  if (!protocol_step && busy_mask(w) != 0) note(Property::deadlock, out.steps);
  if (file.contains("cycle_start")) {
    const auto cs = file["cycle_start"].get<std::size_t>();
    std::vector<std::uint8_t> b1(c.max_encoded_size()), b2(c.max_encoded_size());
    if (cs < worlds.size()) {
      const std::size_t l1 = c.encode(worlds[cs], b1.data());
      const std::size_t l2 = c.encode(w, b2.data());
      out.lasso_closed = l1 == l2 && std::memcmp(b1.data(), b2.data(), l1) == 0 && cs < out.steps;
      if (out.lasso_closed) {
        std::uint16_t busy = 0xFFFF;
        for (std::size_t k = cs; k < worlds.size(); ++k) busy = static_cast<std::uint16_t>(busy & liveness_mask(worlds[k]));
        if (busy & kNotAtRest) note(Property::L2, out.steps);
        if (busy & static_cast<std::uint16_t>(~kNotAtRest)) note(Property::L1, out.steps);
      }
    }
  }
  path.cycle_start = file.contains("cycle_start") ? file["cycle_start"].get<std::size_t>() : SIZE_MAX;
  out.text = trace_text(c, make_trace(c, path));
  return out;
}

}  // namespace roleswap::model
