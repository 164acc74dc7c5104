#include "roleswap/transport/dds.hpp"

#include <map>
#include <mutex>

namespace roleswap::dds {

namespace {
std::mutex g_domains_mutex;
std::map<dds_domainid_t, std::weak_ptr<Domain>>& domains() {
  static std::map<dds_domainid_t, std::weak_ptr<Domain>> m;
  return m;
}
}  // namespace

Domain::Domain(dds_domainid_t id, std::string config)
    : id_(id), config_(std::move(config)),
      entity_(check(dds_create_domain(id, config_.c_str()), "dds_create_domain")) {}

Domain::~Domain() = default;

std::shared_ptr<Domain> Domain::acquire(dds_domainid_t id, const std::string& config_xml) {
  std::lock_guard<std::mutex> lock(g_domains_mutex);
  auto& slot = domains()[id];
  if (auto existing = slot.lock()) {
    if (existing->config() != config_xml)
      throw std::runtime_error("DDS domain " + std::to_string(id) +
                               " already exists in this process with another configuration");
    return existing;
  }
  std::shared_ptr<Domain> created(new Domain(id, config_xml));
  slot = created;
  return created;
}

Participant::Participant(dds_domainid_t id, const std::string& config_xml)
    : domain_(Domain::acquire(id, config_xml)),
      entity_(check(dds_create_participant(id, nullptr, nullptr), "dds_create_participant")) {}

}  // namespace roleswap::dds
