#include "roleswap/fuzz/report.hpp"

#include <stdexcept>

namespace roleswap::fuzz {

using nlohmann::json;

namespace {
json assignment_json(const Assignment& a, std::uint8_t n) {
  json j = json::array();
  for (std::size_t i = 0; i < n; ++i) j.push_back(a[i]);
  return j;
}
json message_json(const Message& m, std::uint8_t n) {
  return {{"type", to_string(m.type)},
          {"from", m.from},
          {"to", m.to},
          {"attempt", {{"seq", m.attempt.seq}, {"incarnation", m.attempt.incarnation}, {"initiator", m.attempt.initiator}}},
          {"sender_incarnation", m.sender_incarnation},
          {"role", m.role},
          {"detail", m.detail},
          {"hint_seq", m.hint_seq},
          {"plan", assignment_json(m.plan, n)}};
}
template <class T>
T ranged(const json& j, const char* key, long lo, long hi) {
  if (!j.contains(key)) throw std::invalid_argument(std::string("replay: missing '") + key + "'");
  const long v = j.at(key).get<long>();
  if (v < lo || v > hi) throw std::invalid_argument(std::string("replay: '") + key + "' out of range");
  return static_cast<T>(v);
}
Assignment assignment_from(const json& j, std::uint8_t n) {
  if (!j.is_array() || j.size() != n) throw std::invalid_argument("replay: an assignment must list one role per robot");
  Assignment a;
  for (std::size_t i = 0; i < n; ++i) {
    const long v = j[i].get<long>();
    if (v < 0 || v > 255) throw std::invalid_argument("replay: role out of range");
    a[i] = static_cast<RoleId>(v);
  }
  return a;
}
Message message_from(const json& j, std::uint8_t n) {
  Message m;
  const std::string type = j.at("type").get<std::string>();
  bool found = false;
  for (std::uint8_t t = 1; t < kMsgTypeCount; ++t)
    if (type == to_string(static_cast<MsgType>(t))) m.type = static_cast<MsgType>(t), found = true;
  if (!found) throw std::invalid_argument("replay: unknown message type '" + type + "'");
  m.from = ranged<RobotId>(j, "from", 0, n - 1);
  m.to = ranged<RobotId>(j, "to", 0, n - 1);
  const json& a = j.at("attempt");
  m.attempt.seq = ranged<std::uint32_t>(a, "seq", 0, 0xFFFFFFFFl);
  m.attempt.incarnation = ranged<std::uint16_t>(a, "incarnation", 0, 0xFFFF);
  m.attempt.initiator = ranged<RobotId>(a, "initiator", 0, 255);
  m.sender_incarnation = ranged<std::uint16_t>(j, "sender_incarnation", 0, 0xFFFF);
  m.role = ranged<RoleId>(j, "role", 0, 255);
  m.detail = ranged<std::uint8_t>(j, "detail", 0, 255);
  m.hint_seq = ranged<std::uint32_t>(j, "hint_seq", 0, 0xFFFFFFFFl);
  m.plan = assignment_from(j.at("plan"), n);
  return m;
}
Variant variant_from(const std::string& s) {
  for (Variant v : {Variant::hardened, Variant::paper_resend, Variant::paper_rollback})
    if (s == to_string(v)) return v;
  throw std::invalid_argument("replay: unknown variant '" + s + "'");
}
}  // namespace

std::string message_text(const Message& m, std::uint8_t robots) {
  std::string s = std::string(to_string(m.type)) + "(" + std::to_string(m.attempt.seq) + "." +
                  std::to_string(m.attempt.initiator) + "." + std::to_string(m.attempt.incarnation);
  if (m.type == MsgType::ack_lock) s += ", role " + (m.role == kNoRole ? std::string("-") : std::to_string(m.role));
  if (m.type == MsgType::swap) {
    s += ", plan [";
    for (std::uint8_t r = 0; r < robots; ++r) s += (r ? " " : "") + (m.plan[r] == kNoRole ? std::string("-") : std::to_string(m.plan[r]));
    s += "]";
  }
  return s + ") " + std::to_string(m.from) + "->" + std::to_string(m.to);
}

std::string steps_text(const TeamConfig& team, const std::vector<Step>& steps) {
  std::string s;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const Step& st = steps[k];
    s += std::to_string(k + 1) + ". t=" + std::to_string(st.at) + "us " + model::to_string(st.kind) + " ";
    switch (st.kind) {
      case ActionKind::deliver:
      case ActionKind::drop:
      case ActionKind::duplicate: s += message_text(st.msg, team.robots); break;
      case ActionKind::initiate: {
        s += "robot " + std::to_string(st.robot) + " proposes [";
        for (std::uint8_t r = 0; r < team.robots; ++r)
          s += (r ? " " : "") + (st.proposal[r] == kNoRole ? std::string("-") : std::to_string(st.proposal[r]));
        s += "]";
        break;
      }
      case ActionKind::timer:
      case ActionKind::crash:
      case ActionKind::partition: s += "robot " + std::to_string(st.robot); break;
      case ActionKind::advance: break;
    }
    if (st.fault_hits != 0) {
      s += " [fault points:";
      for (std::uint8_t site = 0; site < kFaultSiteCount; ++site)
        if ((st.fault_hits >> (16 * site)) & 0xFFFFu) s += std::string(" ") + to_string(static_cast<FaultSite>(site));
      s += "]";
    }
    s += "\n";
  }
  return s;
}

json replay_json(const TeamConfig& team, std::uint64_t seed, Violation property, const std::vector<Step>& steps,
                 const FaultConfig& faults, std::size_t original_length) {
  json js = json::array();
  std::array<int, kMaxRobots> initiations{};
  int drops = 0, dups = 0, crashes = 0, partitions = 0;
  json proposals = json::array();
  std::uint32_t initiators = 0;
  for (const Step& s : steps) {
    json j = {{"kind", model::to_string(s.kind)}, {"at_us", s.at}, {"now_us", s.now}};
    if (s.fault_hits != 0) j["fault_hits"] = s.fault_hits;  // the fuzzer's own key: fault points that fired
    switch (s.kind) {
      case ActionKind::deliver:
      case ActionKind::drop:
      case ActionKind::duplicate: j["message"] = message_json(s.msg, team.robots); break;
      case ActionKind::initiate:
        j["robot"] = s.robot;
        j["proposal"] = assignment_json(s.proposal, team.robots);
        ++initiations[s.robot];
        initiators |= 1u << s.robot;
        if (std::find(proposals.begin(), proposals.end(), j["proposal"]) == proposals.end()) proposals.push_back(j["proposal"]);
        break;
      case ActionKind::timer:
      case ActionKind::crash:
      case ActionKind::partition: j["robot"] = s.robot; break;
      case ActionKind::advance: break;
    }
    drops += s.kind == ActionKind::drop;
    dups += s.kind == ActionKind::duplicate;
    crashes += s.kind == ActionKind::crash;
    partitions += s.kind == ActionKind::partition;
    js.push_back(j);
  }
  json pins = json::object();
  for (std::size_t role = 0; role < team.roles; ++role)
    if (team.pinned_robot[role] != kNoRobot) pins[std::to_string(role)] = team.pinned_robot[role];
  json who = json::array();
  for (RobotId r = 0; r < team.robots; ++r)
    if ((initiators >> r) & 1u) who.push_back(r);
  const Timing& t = team.timing;
  json config = {{"variant", to_string(team.variant)},
                 {"robots", team.robots},
                 {"roles", team.roles},
                 {"pinned", pins},
                 {"initial", assignment_json(team.initial, team.robots)},
                 {"initiators", who},
                 {"attempts", *std::max_element(initiations.begin(), initiations.end())},
                 {"drop", drops},
                 {"dup", dups},
                 {"crash", crashes},
                 {"partitions", partitions},
                 {"fifo", false},
                 {"timing", "async"},
                 {"channel_capacity", 40},
                 {"auto_repair", t.auto_repair},
                 {"timeouts",
                  {{"ack_timeout_us", t.ack_timeout_us},
                   {"lock_timeout_us", t.lock_timeout_us},
                   {"max_resends", t.max_resends},
                   {"backoff_min_us", t.backoff_min_us},
                   {"backoff_max_us", t.backoff_max_us},
                   {"lock_retries", t.lock_retries},
                   {"repair_delay_us", t.repair_delay_us}}}};
  if (!proposals.empty()) config["proposals"] = proposals;
  return {{"format", "roleswap-replay/1"},
          {"property", to_string(property)},
          {"config", config},
          {"steps", js},
          {"fuzz",
           {{"seed", seed},
            {"faults", json::parse(faults.to_json())},
            {"trace_length", original_length},
            {"shrunk_length", steps.size()}}}};
}

ReplayFile parse_replay(const json& j) {
  if (!j.is_object() || j.value("format", std::string{}) != "roleswap-replay/1")
    throw std::invalid_argument("replay: not a roleswap-replay/1 file");
  ReplayFile f;
  const json& c = j.at("config");
  TeamConfig& t = f.team;
  t.variant = variant_from(c.at("variant").get<std::string>());
  t.robots = ranged<std::uint8_t>(c, "robots", 2, 16);
  t.roles = c.contains("roles") ? ranged<std::uint8_t>(c, "roles", 1, t.robots) : t.robots;
  t.initial = c.contains("initial") ? assignment_from(c["initial"], t.robots) : TeamConfig::identity_assignment(t.roles);
  if (c.contains("pinned"))
    for (const auto& [role, robot] : c["pinned"].items()) {
      const long r = std::stol(role), i = robot.get<long>();
      if (r < 0 || r >= t.roles || i < 0 || i >= t.robots) throw std::invalid_argument("replay: pin out of range");
      t.pinned_robot[static_cast<std::size_t>(r)] = static_cast<RobotId>(i);
    }
  if (c.contains("auto_repair")) t.timing.auto_repair = c["auto_repair"].get<bool>();
  if (c.contains("timeouts")) {
    const json& tj = c["timeouts"];
    Timing& tm = t.timing;
    tm.ack_timeout_us = ranged<TimeUs>(tj, "ack_timeout_us", 1, 1'000'000'000);
    tm.lock_timeout_us = ranged<TimeUs>(tj, "lock_timeout_us", 1, 1'000'000'000);
    tm.max_resends = ranged<std::uint8_t>(tj, "max_resends", 0, 20);
    tm.backoff_min_us = ranged<TimeUs>(tj, "backoff_min_us", 0, 1'000'000'000);
    tm.backoff_max_us = ranged<TimeUs>(tj, "backoff_max_us", 0, 1'000'000'000);
    tm.lock_retries = ranged<std::uint8_t>(tj, "lock_retries", 0, 20);
    tm.repair_delay_us = ranged<TimeUs>(tj, "repair_delay_us", 1, 1'000'000'000);
  }
  if (const char* e = check_config(t)) throw std::invalid_argument(std::string("replay: ") + e);
  const std::string p = j.value("property", std::string("none"));
  for (Violation v : {Violation::S1, Violation::S2, Violation::S3, Violation::liveness})
    if (p == to_string(v)) f.property = v;
  if (j.contains("fuzz")) {
    f.fuzz = j["fuzz"];
    f.seed = f.fuzz.value("seed", std::uint64_t{0});
  }
  for (const json& sj : j.at("steps")) {
    Step s;
    const std::string kind = sj.at("kind").get<std::string>();
    bool known = false;
    for (ActionKind k : {ActionKind::deliver, ActionKind::drop, ActionKind::duplicate, ActionKind::timer, ActionKind::initiate,
                         ActionKind::crash, ActionKind::partition})
      if (kind == model::to_string(k)) s.kind = k, known = true;
    if (kind == model::to_string(ActionKind::advance))
      throw std::invalid_argument("replay: an 'advance' step (the explorer's bounded timing) has no meaning in concrete time");
    if (!known) throw std::invalid_argument("replay: unknown step kind '" + kind + "'");
    s.at = sj.value("at_us", TimeUs{0});
    s.now = sj.value("now_us", s.at);
    s.fault_hits = sj.contains("fault_hits") ? ranged<std::uint32_t>(sj, "fault_hits", 0, 0xFFFFFFFFl) : 0;
    if (sj.contains("message")) {
      s.msg = message_from(sj["message"], t.robots);
      s.msg.team = t.team_id;  // the explorer's format leaves the team out: it is the config's
      s.robot = s.kind == ActionKind::deliver ? s.msg.to : s.msg.to;
    } else {
      s.robot = ranged<RobotId>(sj, "robot", 0, t.robots - 1);
    }
    if (s.kind == ActionKind::initiate) s.proposal = assignment_from(sj.at("proposal"), t.robots);
    f.steps.push_back(s);
  }
  return f;
}

}  // namespace roleswap::fuzz
