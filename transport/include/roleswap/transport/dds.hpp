// A thin RAII layer over Cyclone DDS's C API (0.10): entities are deleted when their owner goes,
// errors become exceptions carrying the DDS return code. Nothing here knows about roleswap.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace roleswap::dds {

/// A failed DDS call: what was attempted and the DDS return code.
class Error : public std::runtime_error {
 public:
  Error(const std::string& what, dds_return_t code)
      : std::runtime_error(what + ": " + dds_strretcode(code)), code_(code) {}
  dds_return_t code() const { return code_; }

 private:
  dds_return_t code_;
};

/// Throws Error when `rc` is a DDS error code; returns it otherwise (entity handles are positive).
inline dds_return_t check(dds_return_t rc, const char* what) {
  if (rc < 0) throw Error(what, rc);
  return rc;
}

/// Owns one DDS entity (participant, topic, reader, writer, waitset, condition, domain ...).
/// Deleting an entity deletes its children too, so members must be declared parent first.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  ~Entity() { reset(); }
  void reset() {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = 0;
  }
  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }

 private:
  dds_entity_t handle_ = 0;
};

/// Owns a QoS object; setters return *this so policies chain.
class Qos {
 public:
  Qos() : q_(dds_create_qos()) {}
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos(Qos&& other) noexcept : q_(std::exchange(other.q_, nullptr)) {}
  Qos& operator=(Qos&&) = delete;
  ~Qos() {
    if (q_) dds_delete_qos(q_);
  }
  dds_qos_t* get() const { return q_; }

  Qos& reliable(dds_duration_t max_blocking = DDS_MSECS(100)) {
    dds_qset_reliability(q_, DDS_RELIABILITY_RELIABLE, max_blocking);
    return *this;
  }
  Qos& best_effort() {
    dds_qset_reliability(q_, DDS_RELIABILITY_BEST_EFFORT, 0);
    return *this;
  }
  Qos& keep_last(int32_t depth) {
    dds_qset_history(q_, DDS_HISTORY_KEEP_LAST, depth);
    return *this;
  }
  /// Automatic liveliness: DDS asserts it for the writer as long as its participant runs; a reader
  /// sees the writer "not alive" once `lease` passes without it (a crashed or hung process).
  Qos& liveliness_automatic(dds_duration_t lease) {
    dds_qset_liveliness(q_, DDS_LIVELINESS_AUTOMATIC, lease);
    return *this;
  }
  Qos& transient_local() {
    dds_qset_durability(q_, DDS_DURABILITY_TRANSIENT_LOCAL);
    return *this;
  }
  Qos& volatile_() {
    dds_qset_durability(q_, DDS_DURABILITY_VOLATILE);
    return *this;
  }
  /// Not matched with readers/writers of the same participant: a robot never hears itself.
  Qos& ignore_own_participant() {
    dds_qset_ignorelocal(q_, DDS_IGNORELOCAL_PARTICIPANT);
    return *this;
  }
  Qos& partition(const std::string& name) {
    dds_qset_partition1(q_, name.c_str());
    return *this;
  }
  Qos& partitions(const std::string& a, const std::string& b) {
    const char* names[2] = {a.c_str(), b.c_str()};
    dds_qset_partition(q_, 2, names);
    return *this;
  }

 private:
  dds_qos_t* q_;
};

/// A domain created with an explicit configuration (never from CYCLONEDDS_URI alone: 0.10's
/// dds_create_domain(id, NULL) ignores it). Shared by every participant of a process on that id,
/// because a process can create each domain only once.
class Domain {
 public:
  /// The domain `id` with `config_xml`; reuses the one this process already created for `id`.
  /// Throws when `id` exists with another configuration.
  static std::shared_ptr<Domain> acquire(dds_domainid_t id, const std::string& config_xml);
  dds_domainid_t id() const { return id_; }
  const std::string& config() const { return config_; }
  ~Domain();
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;

 private:
  Domain(dds_domainid_t id, std::string config);
  dds_domainid_t id_;
  std::string config_;
  Entity entity_;
};

/// A participant on a domain acquired above; keeps the domain alive.
class Participant {
 public:
  Participant(dds_domainid_t id, const std::string& config_xml);
  dds_entity_t get() const { return entity_.get(); }

 private:
  std::shared_ptr<Domain> domain_;
  Entity entity_;
};

/// Creates a topic of the IDL type described by `desc`.
inline Entity make_topic(const Participant& p, const dds_topic_descriptor_t& desc, const std::string& name,
                         const Qos* qos = nullptr) {
  return Entity(check(dds_create_topic(p.get(), &desc, name.c_str(), qos ? qos->get() : nullptr, nullptr),
                      "dds_create_topic"));
}
inline Entity make_publisher(const Participant& p, const Qos& qos) {
  return Entity(check(dds_create_publisher(p.get(), qos.get(), nullptr), "dds_create_publisher"));
}
inline Entity make_subscriber(const Participant& p, const Qos& qos) {
  return Entity(check(dds_create_subscriber(p.get(), qos.get(), nullptr), "dds_create_subscriber"));
}
inline Entity make_writer(const Entity& publisher, const Entity& topic, const Qos& qos) {
  return Entity(check(dds_create_writer(publisher.get(), topic.get(), qos.get(), nullptr), "dds_create_writer"));
}
inline Entity make_reader(const Entity& subscriber, const Entity& topic, const Qos& qos) {
  return Entity(check(dds_create_reader(subscriber.get(), topic.get(), qos.get(), nullptr), "dds_create_reader"));
}

/// Samples taken on loan from a reader, returned when this goes out of scope.
template <class T, std::size_t Capacity = 64>
class Taken {
 public:
  explicit Taken(dds_entity_t reader) : reader_(reader) {
    for (auto& p : ptrs_) p = nullptr;
    const dds_return_t n = dds_take(reader, ptrs_, infos_, Capacity, Capacity);
    count_ = n > 0 ? static_cast<std::size_t>(n) : 0;
  }
  Taken(const Taken&) = delete;
  Taken& operator=(const Taken&) = delete;
  ~Taken() {
    if (count_ > 0) dds_return_loan(reader_, ptrs_, static_cast<int32_t>(count_));
  }
  std::size_t size() const { return count_; }
  /// False for the invalid samples that only carry a state change (disposed, no writers).
  bool valid(std::size_t i) const { return infos_[i].valid_data; }
  const T& operator[](std::size_t i) const { return *static_cast<const T*>(ptrs_[i]); }
  const dds_sample_info_t& info(std::size_t i) const { return infos_[i]; }

 private:
  dds_entity_t reader_;
  void* ptrs_[Capacity];
  dds_sample_info_t infos_[Capacity];
  std::size_t count_ = 0;
};

/// A waitset with its attached conditions; wait() blocks until one triggers or the timeout passes.
class WaitSet {
 public:
  explicit WaitSet(const Participant& p)
      : ws_(check(dds_create_waitset(p.get()), "dds_create_waitset")) {}
  void attach(dds_entity_t condition, dds_attach_t token) {
    check(dds_waitset_attach(ws_.get(), condition, token), "dds_waitset_attach");
  }
  /// Returns how many conditions triggered (0 on timeout).
  int wait(dds_duration_t timeout) {
    return check(dds_waitset_wait(ws_.get(), nullptr, 0, timeout), "dds_waitset_wait");
  }
  dds_entity_t get() const { return ws_.get(); }

 private:
  Entity ws_;
};

/// A condition that triggers when a reader holds samples in any state.
inline Entity make_read_condition(const Entity& reader) {
  return Entity(check(dds_create_readcondition(reader.get(), DDS_ANY_STATE), "dds_create_readcondition"));
}

/// A condition any thread can trigger (used to wake a waitset for shutdown).
class GuardCondition {
 public:
  explicit GuardCondition(const Participant& p)
      : gc_(check(dds_create_guardcondition(p.get()), "dds_create_guardcondition")) {}
  void trigger() { dds_set_guardcondition(gc_.get(), true); }
  bool triggered() const {
    bool v = false;
    dds_read_guardcondition(gc_.get(), &v);
    return v;
  }
  dds_entity_t get() const { return gc_.get(); }

 private:
  Entity gc_;
};

inline std::uint32_t publication_matched(const Entity& writer) {
  dds_publication_matched_status_t s{};
  check(dds_get_publication_matched_status(writer.get(), &s), "dds_get_publication_matched_status");
  return s.current_count;
}
inline std::uint32_t subscription_matched(const Entity& reader) {
  dds_subscription_matched_status_t s{};
  check(dds_get_subscription_matched_status(reader.get(), &s), "dds_get_subscription_matched_status");
  return s.current_count;
}

}  // namespace roleswap::dds
