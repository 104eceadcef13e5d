#include "drive_protocol/drive_client.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pgpc::drive_protocol {

namespace {

bool differs(double a, double b, double tolerance) noexcept {
  return std::abs(a - b) > tolerance * std::max({1.0, std::abs(a), std::abs(b)});
}

}  // namespace

std::string identity_mismatch(const IdentityReply& reply, const ExpectedDrives& expected) {
  char text[256];
  if (reply.drive_count != expected.drive_count) {
    std::snprintf(text, sizeof text, "drive count differs: the drives report %d, the robot has %d",
                  reply.drive_count, expected.drive_count);
    return text;
  }
  const double tol = expected.tolerance;
  for (int i = 0; i < expected.drive_count; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (differs(reply.drives[u].gear_ratio, expected.gear_ratio[u], tol)) {
      std::snprintf(text, sizeof text,
                    "gear ratio of drive %d (0-based) differs: the drives report %g, the robot "
                    "has %g",
                    i, reply.drives[u].gear_ratio, expected.gear_ratio[u]);
      return text;
    }
    if (differs(reply.drives[u].torque_limit, expected.torque_limit[u], tol)) {
      std::snprintf(text, sizeof text,
                    "torque limit of drive %d (0-based) differs: the drives report %g N m, the "
                    "robot has %g N m",
                    i, reply.drives[u].torque_limit, expected.torque_limit[u]);
      return text;
    }
  }
  if (differs(reply.sample_time, expected.sample_time, tol)) {
    std::snprintf(text, sizeof text,
                  "sample time differs: the drives run Ts = %g s, the deploy file has %g s",
                  reply.sample_time, expected.sample_time);
    return text;
  }
  return "";
}

void DriveClient::configure(const Endpoint& drives, int drive_count, const LinkKey& key,
                            std::uint32_t first_sequence) {
  if (drive_count < 1 || drive_count > kMaxDrives) {
    throw std::invalid_argument("DriveClient: drive count must be in 1.." +
                                std::to_string(kMaxDrives));
  }
  drives_ = drives;
  m_ = drive_count;
  psk_ = key;
  hello_key_.set(derive_key(key, kHelloLabel));
  session_key_.clear();
  tx_sequence_.reset(first_sequence);
  rx_sequence_.reset();
  awaiting_identity_ = awaiting_actual_ = identified_ = false;
  identity_ = IdentityReply();
  actual_ = ActualFrame();
  actual_.drive_count = m_;
  counters_ = DriveClientCounters();
}

void DriveClient::count_send(bool ok) noexcept {
  if (ok) {
    ++counters_.frames_sent;
  } else {
    ++counters_.send_errors;
  }
}

std::size_t DriveClient::identity_request(std::uint8_t* out, std::size_t capacity) noexcept {
  IdentityRequest request;
  if (!make_nonce(request.nonce)) {
    ++counters_.nonce_failures;
    return 0;
  }
  identity_sequence_ = tx_sequence_.next();
  request.sequence = identity_sequence_;
  nonce_ = request.nonce;
  awaiting_identity_ = true;
  const std::size_t n = encode(request, out, capacity);
  if (n > 0) seal(hello_key_, out, n);
  return n;
}

std::size_t DriveClient::target(std::uint64_t k, std::uint16_t controlword, const double* torque,
                                std::uint8_t* out, std::size_t capacity) noexcept {
  TargetFrame f;
  f.sequence = tx_sequence_.next();
  f.sample = k;
  f.drive_count = m_;
  for (int i = 0; i < m_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    f.drives[u].controlword = controlword;
    f.drives[u].torque = torque != nullptr ? torque[u] : 0.0;
  }
  awaited_sample_ = k;
  awaiting_actual_ = true;
  const std::size_t n = encode(f, out, capacity);
  if (n > 0) seal(session_key_, out, n);
  return n;
}

Received DriveClient::drop_invalid(std::uint64_t& counter) noexcept {
  ++counter;
  return Received::kDropped;
}

Received DriveClient::receive(const std::uint8_t* data, std::size_t size,
                              const Endpoint& from) noexcept {
  ++counters_.datagrams;
  if (from != drives_) return drop_invalid(counters_.dropped_foreign);
  FrameHeader header;
  const DecodeStatus h = decode_header(data, size, header);
  if (h != DecodeStatus::kOk) {
    ++counters_.consecutive_errors;
    return drop_invalid(h == DecodeStatus::kBadCrc ? counters_.dropped_crc
                                                   : counters_.dropped_invalid);
  }
  if (header.type == FrameType::kIdentityReply) {
    IdentityReply reply;
    if (decode(data, size, reply) != DecodeStatus::kOk) {
      ++counters_.consecutive_errors;
      return drop_invalid(counters_.dropped_invalid);
    }
    counters_.consecutive_errors = 0;
    if (!awaiting_identity_ || reply.sequence != identity_sequence_) {
      return drop_invalid(counters_.dropped_unexpected);
    }
    const MacKey key(derive_session_key(psk_, nonce_, reply.nonce));
    if (!verify_mac(key, data, size)) return drop_invalid(counters_.dropped_bad_mac);
    session_key_ = key;
    rx_sequence_.reset();  // the drives' numbers of a new session may start anywhere
    awaiting_identity_ = false;
    identity_ = reply;
    identified_ = true;
    ++counters_.identity_replies;
    return Received::kIdentity;
  }
  if (header.type != FrameType::kActual) {
    ++counters_.consecutive_errors;
    return drop_invalid(counters_.dropped_invalid);
  }
  if (decode(data, size, scratch_) != DecodeStatus::kOk) {
    ++counters_.consecutive_errors;
    return drop_invalid(counters_.dropped_invalid);
  }
  if (!verify_mac(session_key_, data, size)) {
    ++counters_.consecutive_errors;
    return drop_invalid(counters_.dropped_bad_mac);
  }
  counters_.consecutive_errors = 0;
  if (scratch_.drive_count != m_) return drop_invalid(counters_.dropped_invalid);
  const SequenceVerdict v = rx_sequence_.check(scratch_.sequence);
  if (v == SequenceVerdict::kDuplicate) return drop_invalid(counters_.dropped_duplicate);
  if (!accepted(v)) return drop_invalid(counters_.dropped_out_of_sequence);
  if (!awaiting_actual_ || scratch_.sample != awaited_sample_) {
    return drop_invalid(counters_.dropped_late);  // never taken for this sample's answer
  }
  awaiting_actual_ = false;
  actual_ = scratch_;
  ++counters_.actual_accepted;
  return Received::kActual;
}

bool DriveClient::all_in(DriveState state) const noexcept {
  for (int i = 0; i < m_; ++i) {
    if (drive(i).state != state) return false;
  }
  return true;
}

int DriveClient::first_in_fault() const noexcept {
  for (int i = 0; i < m_; ++i) {
    if (drive(i).state == DriveState::kFault) return i;
  }
  return -1;
}

int DriveClient::first_with_fault() const noexcept {
  for (int i = 0; i < m_; ++i) {
    if (drive(i).state == DriveState::kFault || drive(i).fault_code != FaultCode::kNone) return i;
  }
  return -1;
}

int DriveClient::first_not_running() const noexcept {
  for (int i = 0; i < m_; ++i) {
    if (drive(i).state != DriveState::kOperationEnabled ||
        drive(i).fault_code != FaultCode::kNone) {
      return i;
    }
  }
  return -1;
}

std::uint16_t DriveClient::bring_up_controlword() const noexcept {
  const bool ready = all_in(DriveState::kReadyToSwitchOn) || all_in(DriveState::kOperationEnabled);
  return ready ? controlword::kEnableOperation : controlword::kShutdown;
}

}  // namespace pgpc::drive_protocol
