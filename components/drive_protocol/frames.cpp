#include "drive_protocol/frames.hpp"

#include <cmath>
#include <cstring>

#include "drive_protocol/crc32.hpp"

namespace pgpc::drive_protocol {
namespace {

// Little-endian field access by shifts: independent of the host's byte order and alignment.
void put_u8(std::uint8_t* p, std::uint8_t v) noexcept { p[0] = v; }
void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v & 0xFFu);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu);
}
void put_u64(std::uint8_t* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu);
}
void put_f64(std::uint8_t* p, double v) noexcept {
  static_assert(sizeof(double) == 8, "binary64 doubles");
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  put_u64(p, bits);
}

std::uint16_t get_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
double get_f64(const std::uint8_t* p) noexcept {
  const std::uint64_t bits = get_u64(p);
  double v = 0.0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

// Header offsets.
constexpr std::size_t kMagicAt = 0, kVersionAt = 4, kTypeAt = 5, kCountAt = 6, kFlagsAt = 7,
                      kSequenceAt = 8, kSampleAt = 12;

/// Writes the header and zeroes the body; returns the frame size or 0.
std::size_t begin(FrameType type, int drive_count, std::uint32_t sequence, std::uint64_t sample,
                  std::uint8_t* out, std::size_t capacity) noexcept {
  const std::size_t size = frame_size(type, drive_count);
  if (size == 0 || out == nullptr || capacity < size) return 0;
  std::memset(out, 0, size);
  put_u32(out + kMagicAt, kMagic);
  put_u8(out + kVersionAt, kProtocolVersion);
  put_u8(out + kTypeAt, static_cast<std::uint8_t>(type));
  put_u8(out + kCountAt, static_cast<std::uint8_t>(drive_count));
  put_u8(out + kFlagsAt, 0);
  put_u32(out + kSequenceAt, sequence);
  put_u64(out + kSampleAt, sample);
  return size;
}

/// Appends the CRC of out[0, size - 4) (the MAC still zero: unsealed) and returns size.
std::size_t finish(std::uint8_t* out, std::size_t size) noexcept {
  put_u32(out + size - kCrcSize, crc32(out, size - kCrcSize));
  return size;
}

bool known_type(std::uint8_t t) noexcept {
  return t >= static_cast<std::uint8_t>(FrameType::kTarget) &&
         t <= static_cast<std::uint8_t>(FrameType::kControlReply);
}

/// Types whose header drive_count describes a body of drives.
bool carries_drives(FrameType t) noexcept {
  return t == FrameType::kTarget || t == FrameType::kActual || t == FrameType::kIdentityReply;
}

DecodeStatus expect(const std::uint8_t* data, std::size_t size, FrameType type,
                    FrameHeader& header) noexcept {
  const DecodeStatus s = decode_header(data, size, header);
  if (s != DecodeStatus::kOk) return s;
  return header.type == type ? DecodeStatus::kOk : DecodeStatus::kBadType;
}

}  // namespace

const char* to_string(FrameType type) noexcept {
  switch (type) {
    case FrameType::kTarget:
      return "target";
    case FrameType::kActual:
      return "actual";
    case FrameType::kIdentityRequest:
      return "identity_request";
    case FrameType::kIdentityReply:
      return "identity_reply";
    case FrameType::kControl:
      return "control";
    case FrameType::kControlReply:
      return "control_reply";
  }
  return "unknown";
}

const char* to_string(DecodeStatus status) noexcept {
  switch (status) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kTooShort:
      return "too_short";
    case DecodeStatus::kBadCrc:
      return "bad_crc";
    case DecodeStatus::kBadMagic:
      return "bad_magic";
    case DecodeStatus::kBadVersion:
      return "bad_version";
    case DecodeStatus::kBadType:
      return "bad_type";
    case DecodeStatus::kBadDriveCount:
      return "bad_drive_count";
    case DecodeStatus::kBadSize:
      return "bad_size";
    case DecodeStatus::kNonFinite:
      return "non_finite";
    case DecodeStatus::kBadValue:
      return "bad_value";
  }
  return "unknown";
}

const char* to_string(ControlOp op) noexcept {
  switch (op) {
    case ControlOp::kSetDropPercent:
      return "set_drop_percent";
    case ControlOp::kSetDropReplyPercent:
      return "set_drop_reply_percent";
    case ControlOp::kSetDelay:
      return "set_delay";
    case ControlOp::kSetCorruptPercent:
      return "set_corrupt_percent";
    case ControlOp::kFreezeEncoder:
      return "freeze_encoder";
    case ControlOp::kReleaseEncoder:
      return "release_encoder";
    case ControlOp::kRaiseFault:
      return "raise_fault";
    case ControlOp::kClearInjections:
      return "clear_injections";
  }
  return "unknown";
}

const char* to_string(ControlResult result) noexcept {
  switch (result) {
    case ControlResult::kOk:
      return "ok";
    case ControlResult::kUnknownOp:
      return "unknown_op";
    case ControlResult::kBadDrive:
      return "bad_drive";
    case ControlResult::kBadValue:
      return "bad_value";
    case ControlResult::kRefused:
      return "refused";
    case ControlResult::kFull:
      return "full";
  }
  return "unknown";
}

void set_robot_name(IdentityReply& reply, const char* name) noexcept {
  reply.robot_name.fill('\0');
  if (name == nullptr) return;
  for (std::size_t i = 0; i + 1 < kRobotNameSize && name[i] != '\0'; ++i) {
    reply.robot_name[i] = name[i];
  }
}

DecodeStatus decode_header(const std::uint8_t* data, std::size_t size,
                           FrameHeader& header) noexcept {
  if (data == nullptr || size < kHeaderSize + kTrailerSize) return DecodeStatus::kTooShort;
  // The CRC first: a flipped bit anywhere (magic and length fields included) is a link error.
  if (crc32(data, size - kCrcSize) != get_u32(data + size - kCrcSize)) {
    return DecodeStatus::kBadCrc;
  }
  if (get_u32(data + kMagicAt) != kMagic) return DecodeStatus::kBadMagic;
  if (data[kVersionAt] != kProtocolVersion) return DecodeStatus::kBadVersion;
  if (!known_type(data[kTypeAt])) return DecodeStatus::kBadType;
  const auto type = static_cast<FrameType>(data[kTypeAt]);
  const int count = data[kCountAt];
  if (count > kMaxDrives || (!carries_drives(type) && count != 0)) {
    return DecodeStatus::kBadDriveCount;
  }
  if (size != frame_size(type, count)) return DecodeStatus::kBadSize;
  header.type = type;
  header.drive_count = count;
  header.sequence = get_u32(data + kSequenceAt);
  header.sample = get_u64(data + kSampleAt);
  return DecodeStatus::kOk;
}

// --- Target: header | per drive: controlword u16, reserved u16, torque f64 | MAC | CRC ---

std::size_t encode(const TargetFrame& f, std::uint8_t* out, std::size_t capacity) noexcept {
  const std::size_t size =
      begin(FrameType::kTarget, f.drive_count, f.sequence, f.sample, out, capacity);
  if (size == 0) return 0;
  for (int i = 0; i < f.drive_count; ++i) {
    std::uint8_t* p = out + kHeaderSize + kTargetDriveSize * static_cast<std::size_t>(i);
    const DriveTarget& d = f.drives[static_cast<std::size_t>(i)];
    put_u16(p + 0, d.controlword);
    put_f64(p + 4, d.torque);
  }
  return finish(out, size);
}

DecodeStatus decode(const std::uint8_t* data, std::size_t size, TargetFrame& f) noexcept {
  FrameHeader h;
  const DecodeStatus s = expect(data, size, FrameType::kTarget, h);
  if (s != DecodeStatus::kOk) return s;
  for (int i = 0; i < h.drive_count; ++i) {
    const std::uint8_t* p = data + kHeaderSize + kTargetDriveSize * static_cast<std::size_t>(i);
    if (!std::isfinite(get_f64(p + 4))) return DecodeStatus::kNonFinite;
  }
  f.sequence = h.sequence;
  f.sample = h.sample;
  f.drive_count = h.drive_count;
  for (int i = 0; i < h.drive_count; ++i) {
    const std::uint8_t* p = data + kHeaderSize + kTargetDriveSize * static_cast<std::size_t>(i);
    DriveTarget& d = f.drives[static_cast<std::size_t>(i)];
    d.controlword = get_u16(p + 0);
    d.torque = get_f64(p + 4);
  }
  return DecodeStatus::kOk;
}

// --- Actual: header | answered_sequence u32, rx_errors u32, drive_sample u64 |
//     per drive: statusword u16, state u8, reserved u8, fault u16, reserved u16,
//                position f64, velocity f64, torque f64 | MAC | CRC ---

std::size_t encode(const ActualFrame& f, std::uint8_t* out, std::size_t capacity) noexcept {
  const std::size_t size =
      begin(FrameType::kActual, f.drive_count, f.sequence, f.sample, out, capacity);
  if (size == 0) return 0;
  put_u32(out + kHeaderSize + 0, f.answered_sequence);
  put_u32(out + kHeaderSize + 4, f.rx_errors);
  put_u64(out + kHeaderSize + 8, f.drive_sample);
  for (int i = 0; i < f.drive_count; ++i) {
    std::uint8_t* p =
        out + kHeaderSize + kActualPrefixSize + kActualDriveSize * static_cast<std::size_t>(i);
    const DriveActual& d = f.drives[static_cast<std::size_t>(i)];
    put_u16(p + 0, d.statusword);
    put_u8(p + 2, static_cast<std::uint8_t>(d.state));
    put_u16(p + 4, static_cast<std::uint16_t>(d.fault_code));
    put_f64(p + 8, d.position);
    put_f64(p + 16, d.velocity);
    put_f64(p + 24, d.torque);
  }
  return finish(out, size);
}

DecodeStatus decode(const std::uint8_t* data, std::size_t size, ActualFrame& f) noexcept {
  FrameHeader h;
  const DecodeStatus s = expect(data, size, FrameType::kActual, h);
  if (s != DecodeStatus::kOk) return s;
  for (int i = 0; i < h.drive_count; ++i) {
    const std::uint8_t* p =
        data + kHeaderSize + kActualPrefixSize + kActualDriveSize * static_cast<std::size_t>(i);
    if (p[2] >= kDriveStateCount) return DecodeStatus::kBadValue;
    if (!std::isfinite(get_f64(p + 8)) || !std::isfinite(get_f64(p + 16)) ||
        !std::isfinite(get_f64(p + 24))) {
      return DecodeStatus::kNonFinite;
    }
  }
  f.sequence = h.sequence;
  f.sample = h.sample;
  f.drive_count = h.drive_count;
  f.answered_sequence = get_u32(data + kHeaderSize + 0);
  f.rx_errors = get_u32(data + kHeaderSize + 4);
  f.drive_sample = get_u64(data + kHeaderSize + 8);
  for (int i = 0; i < h.drive_count; ++i) {
    const std::uint8_t* p =
        data + kHeaderSize + kActualPrefixSize + kActualDriveSize * static_cast<std::size_t>(i);
    DriveActual& d = f.drives[static_cast<std::size_t>(i)];
    d.statusword = get_u16(p + 0);
    d.state = static_cast<DriveState>(p[2]);
    d.fault_code = static_cast<FaultCode>(get_u16(p + 4));
    d.position = get_f64(p + 8);
    d.velocity = get_f64(p + 16);
    d.torque = get_f64(p + 24);
  }
  return DecodeStatus::kOk;
}

// --- Identity request: header (drive_count 0) | the bridge's nonce [16] | MAC | CRC ---

std::size_t encode(const IdentityRequest& f, std::uint8_t* out, std::size_t capacity) noexcept {
  const std::size_t size = begin(FrameType::kIdentityRequest, 0, f.sequence, 0, out, capacity);
  if (size == 0) return 0;
  std::memcpy(out + kHeaderSize, f.nonce.data(), kNonceSize);
  return finish(out, size);
}

DecodeStatus decode(const std::uint8_t* data, std::size_t size, IdentityRequest& f) noexcept {
  FrameHeader h;
  const DecodeStatus s = expect(data, size, FrameType::kIdentityRequest, h);
  if (s != DecodeStatus::kOk) return s;
  f.sequence = h.sequence;
  std::memcpy(f.nonce.data(), data + kHeaderSize, kNonceSize);
  return s;
}

// --- Identity reply: header | version major, minor, patch u16, reserved u16,
//     sample_time f64, watchdog_timeout f64, robot_name char[32], the drives' nonce [16] |
//     per drive: gear_ratio f64, torque_limit f64 | MAC | CRC ---

constexpr std::size_t kNameAt = kHeaderSize + 24;
constexpr std::size_t kReplyNonceAt = kNameAt + kRobotNameSize;
constexpr std::size_t kIdentityDrivesAt = kHeaderSize + kIdentityPrefixSize;
static_assert(kReplyNonceAt + kNonceSize == kIdentityDrivesAt, "identity reply layout");

std::size_t encode(const IdentityReply& f, std::uint8_t* out, std::size_t capacity) noexcept {
  const std::size_t size =
      begin(FrameType::kIdentityReply, f.drive_count, f.sequence, f.sample, out, capacity);
  if (size == 0) return 0;
  put_u16(out + kHeaderSize + 0, f.version_major);
  put_u16(out + kHeaderSize + 2, f.version_minor);
  put_u16(out + kHeaderSize + 4, f.version_patch);
  put_f64(out + kHeaderSize + 8, f.sample_time);
  put_f64(out + kHeaderSize + 16, f.watchdog_timeout);
  for (std::size_t i = 0; i + 1 < kRobotNameSize && f.robot_name[i] != '\0'; ++i) {
    out[kNameAt + i] = static_cast<std::uint8_t>(f.robot_name[i]);
  }
  std::memcpy(out + kReplyNonceAt, f.nonce.data(), kNonceSize);
  for (int i = 0; i < f.drive_count; ++i) {
    std::uint8_t* p = out + kIdentityDrivesAt + kIdentityDriveSize * static_cast<std::size_t>(i);
    put_f64(p + 0, f.drives[static_cast<std::size_t>(i)].gear_ratio);
    put_f64(p + 8, f.drives[static_cast<std::size_t>(i)].torque_limit);
  }
  return finish(out, size);
}

DecodeStatus decode(const std::uint8_t* data, std::size_t size, IdentityReply& f) noexcept {
  FrameHeader h;
  const DecodeStatus s = expect(data, size, FrameType::kIdentityReply, h);
  if (s != DecodeStatus::kOk) return s;
  if (!std::isfinite(get_f64(data + kHeaderSize + 8)) ||
      !std::isfinite(get_f64(data + kHeaderSize + 16))) {
    return DecodeStatus::kNonFinite;
  }
  for (int i = 0; i < h.drive_count; ++i) {
    const std::uint8_t* p =
        data + kIdentityDrivesAt + kIdentityDriveSize * static_cast<std::size_t>(i);
    if (!std::isfinite(get_f64(p + 0)) || !std::isfinite(get_f64(p + 8))) {
      return DecodeStatus::kNonFinite;
    }
  }
  f.sequence = h.sequence;
  f.sample = h.sample;
  f.drive_count = h.drive_count;
  f.version_major = get_u16(data + kHeaderSize + 0);
  f.version_minor = get_u16(data + kHeaderSize + 2);
  f.version_patch = get_u16(data + kHeaderSize + 4);
  f.sample_time = get_f64(data + kHeaderSize + 8);
  f.watchdog_timeout = get_f64(data + kHeaderSize + 16);
  for (std::size_t i = 0; i < kRobotNameSize; ++i) {
    f.robot_name[i] = static_cast<char>(data[kNameAt + i]);
  }
  f.robot_name[kRobotNameSize - 1] = '\0';
  std::memcpy(f.nonce.data(), data + kReplyNonceAt, kNonceSize);
  for (int i = 0; i < h.drive_count; ++i) {
    const std::uint8_t* p =
        data + kIdentityDrivesAt + kIdentityDriveSize * static_cast<std::size_t>(i);
    f.drives[static_cast<std::size_t>(i)].gear_ratio = get_f64(p + 0);
    f.drives[static_cast<std::size_t>(i)].torque_limit = get_f64(p + 8);
  }
  return DecodeStatus::kOk;
}

// --- Control / control reply: header | op u16, drive u16, fault_code u16, result u16,
//     value f64 | MAC | CRC ---

std::size_t encode(const ControlMessage& f, FrameType type, std::uint8_t* out,
                   std::size_t capacity) noexcept {
  if (type != FrameType::kControl && type != FrameType::kControlReply) return 0;
  const std::size_t size = begin(type, 0, f.sequence, 0, out, capacity);
  if (size == 0) return 0;
  put_u16(out + kHeaderSize + 0, static_cast<std::uint16_t>(f.op));
  put_u16(out + kHeaderSize + 2, f.drive);
  put_u16(out + kHeaderSize + 4, f.fault_code);
  put_u16(out + kHeaderSize + 6, static_cast<std::uint16_t>(f.result));
  put_f64(out + kHeaderSize + 8, f.value);
  return finish(out, size);
}

DecodeStatus decode(const std::uint8_t* data, std::size_t size, ControlMessage& f,
                    FrameType& type) noexcept {
  FrameHeader h;
  const DecodeStatus s = decode_header(data, size, h);
  if (s != DecodeStatus::kOk) return s;
  if (h.type != FrameType::kControl && h.type != FrameType::kControlReply) {
    return DecodeStatus::kBadType;
  }
  const double value = get_f64(data + kHeaderSize + 8);
  if (!std::isfinite(value)) return DecodeStatus::kNonFinite;
  type = h.type;
  f.sequence = h.sequence;
  f.op = static_cast<ControlOp>(get_u16(data + kHeaderSize + 0));
  f.drive = get_u16(data + kHeaderSize + 2);
  f.fault_code = get_u16(data + kHeaderSize + 4);
  f.result = static_cast<ControlResult>(get_u16(data + kHeaderSize + 6));
  f.value = value;
  return DecodeStatus::kOk;
}

}  // namespace pgpc::drive_protocol
