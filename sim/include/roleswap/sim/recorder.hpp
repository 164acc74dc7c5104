// Match recordings and the replay viewer. A recording is one compact JSON document (positions in
// millimetres, angles in milliradians, times in milliseconds); the viewer (sim/viewer/viewer.html,
// compiled into the library) is a self-contained HTML page, and html() embeds a recording into it
// so that one file shows one match.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "roleswap/sim/controller.hpp"
#include "roleswap/sim/world.hpp"

namespace roleswap::sim {

struct MatchConfig;

class Recorder {
 public:
  void begin(const MatchConfig& config, const std::string& home, const std::string& away);
  /// One frame: every robot's pose, trailer heading and role, and the ball.
  void frame(double time, const World& world, const std::vector<std::string>& roles);
  void message(double time, TeamSide team, const Message& message);
  void event(double time, const std::string& kind, const std::string& detail);
  void finish(const nlohmann::json& report);

  std::size_t frame_count() const { return frames_.size(); }
  nlohmann::json to_json() const;

 private:
  nlohmann::json meta_;
  nlohmann::json report_;
  std::vector<std::string> role_names_;
  std::vector<nlohmann::json> frames_;
  std::vector<nlohmann::json> messages_;
  std::vector<nlohmann::json> events_;
  int role_index(const std::string& role);
};

/// The viewer page as compiled in (no recording: it offers to open a recording file).
std::string_view viewer_template();
/// The viewer page with `recording` embedded.
std::string viewer_html(const nlohmann::json& recording);

/// Writes text to a file or throws std::runtime_error naming it.
void write_text_file(const std::string& path, std::string_view text);

}  // namespace roleswap::sim
