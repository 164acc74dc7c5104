#include "roleswap/sim/recorder.hpp"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include "roleswap/sim/match.hpp"

namespace roleswap::sim {

namespace {
long long mm(double v) { return std::llround(v * 1000.0); }
constexpr std::string_view kPlaceholder = "__ROLESWAP_RECORDING__";
}  // namespace

void Recorder::begin(const MatchConfig& config, const std::string& home, const std::string& away) {
  const FieldParams& f = config.world.field;
  const RobotParams& r = config.world.robot;
  nlohmann::json spots = nlohmann::json::array();
  for (const auto& s : f.penalty_spots()) spots.push_back({s[0], s[1]});
  meta_ = {
      {"format", "roleswap-sim-recording"},
      {"version", 1},
      {"seed", config.seed},
      {"home", home},
      {"away", away},
      {"robots_per_team", config.world.robots_per_team},
      {"with_trailer", r.with_trailer},
      {"ball_radius", config.world.ball.radius},
      {"field",
       {{"length", f.length}, {"width", f.width}, {"wall_thickness", f.wall_thickness},
        {"goal_width", f.goal_width}, {"goal_depth", f.goal_depth},
        {"penalty_area_depth", f.penalty_area_depth}, {"penalty_area_width", f.penalty_area_width},
        {"spots", spots}}},
      {"robot",
       {{"drive_length", r.drive_length}, {"drive_width", r.drive_width},
        {"trailer_length", r.trailer_length}, {"trailer_width", r.trailer_width},
        {"scoop_depth", r.scoop_depth}, {"scoop_inner_width", r.scoop_inner_width}}},
  };
  frames_.clear();
  messages_.clear();
  events_.clear();
  role_names_.clear();
  report_ = nullptr;
}

int Recorder::role_index(const std::string& role) {
  for (std::size_t i = 0; i < role_names_.size(); ++i)
    if (role_names_[i] == role) return static_cast<int>(i);
  role_names_.push_back(role);
  return static_cast<int>(role_names_.size() - 1);
}

void Recorder::frame(double time, const World& world, const std::vector<std::string>& roles) {
  nlohmann::json f = nlohmann::json::array();
  const BallState b = world.ball();
  f.push_back(mm(time));
  f.push_back(mm(b.x));
  f.push_back(mm(b.y));
  for (int i = 0; i < world.robot_count(); ++i) {
    const RobotState s = world.robot(i);
    f.push_back(mm(s.pose.x));
    f.push_back(mm(s.pose.y));
    f.push_back(mm(s.pose.theta));
    f.push_back(mm(s.trailer.theta));
    f.push_back(role_index(static_cast<std::size_t>(i) < roles.size() ? roles[static_cast<std::size_t>(i)] : ""));
  }
  frames_.push_back(std::move(f));
}

void Recorder::message(double time, TeamSide team, const Message& m) {
  messages_.push_back({mm(time), static_cast<int>(team), static_cast<int>(m.from),
                       m.to == kNoRobot ? -1 : static_cast<int>(m.to), m.topic});
}

void Recorder::event(double time, const std::string& kind, const std::string& detail) {
  events_.push_back({mm(time), kind, detail});
}

void Recorder::finish(const nlohmann::json& report) { report_ = report; }

nlohmann::json Recorder::to_json() const {
  nlohmann::json j = meta_;
  j["roles"] = role_names_;
  j["frames"] = frames_;
  j["messages"] = messages_;
  j["events"] = events_;
  j["report"] = report_;
  return j;
}

std::string viewer_html(const nlohmann::json& recording) {
  std::string page(viewer_template());
  std::string data = recording.dump();
  // Inside <script> the only sequence to avoid is "</"; "<\/" is the same JSON string.
  std::string safe;
  safe.reserve(data.size() + 16);
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (data[i] == '<' && i + 1 < data.size() && data[i + 1] == '/') {
      safe += "<\\/";
      ++i;
    } else {
      safe += data[i];
    }
  }
  const auto at = page.find(kPlaceholder);
  if (at == std::string::npos) throw std::logic_error("viewer template has no recording placeholder");
  page.replace(at, kPlaceholder.size(), safe);
  return page;
}

void write_text_file(const std::string& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot open '" + path + "' for writing");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace roleswap::sim
