#include "core/zip.h"

#include <array>
#include <set>

#include "core/error.h"

namespace toi {
namespace {

constexpr uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50, kZip64LocatorSig = 0x07064b50;
constexpr size_t kLocalSize = 30, kCentralSize = 46, kEndSize = 22, kZip64EndSize = 56, kZip64LocatorSize = 20;

// Little-endian reads with bounds checks; every failure names the origin.
class Reader {
 public:
  Reader(std::string_view bytes, const std::string& origin) : b_(bytes), origin_(origin) {}
  [[noreturn]] void fail(const std::string& what) const { throw Error(origin_, 0, "zip archive: " + what); }
  void need(uint64_t pos, uint64_t n, const char* what) const {
    if (pos > b_.size() || n > b_.size() - pos)
      fail(std::string("truncated (") + what + " at byte " + std::to_string(pos) + " reaches beyond the " +
           std::to_string(b_.size()) + "-byte file)");
  }
  uint64_t le(uint64_t pos, int n) const {
    uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= uint64_t(static_cast<uint8_t>(b_[pos + k])) << (8 * k);
    return v;
  }
  uint16_t u16(uint64_t pos) const { return static_cast<uint16_t>(le(pos, 2)); }
  uint32_t u32(uint64_t pos) const { return static_cast<uint32_t>(le(pos, 4)); }
  uint64_t u64(uint64_t pos) const { return le(pos, 8); }
  std::string_view view(uint64_t pos, uint64_t n) const { return b_.substr(pos, n); }
  uint64_t size() const { return b_.size(); }

 private:
  std::string_view b_;
  const std::string& origin_;
};

// The end of central directory record: searched backwards over the comment (at most 64 KiB).
uint64_t find_end_record(const Reader& r) {
  if (r.size() < kEndSize) r.fail("truncated (no end of central directory record)");
  const uint64_t last = r.size() - kEndSize;
  const uint64_t first = last > 0xffff ? last - 0xffff : 0;
  for (uint64_t pos = last + 1; pos-- > first;)
    if (r.u32(pos) == kEndSig && pos + kEndSize + r.u16(pos + 20) == r.size()) return pos;
  r.fail("truncated or not a zip archive (no end of central directory record)");
}

// Replaces the 0xffff.. placeholders of a central header from its zip64 extra field (id 1).
void apply_zip64_extra(const Reader& r, uint64_t extra, uint64_t extra_len, ZipEntry& e, uint64_t& local,
                       bool need_size, bool need_csize, bool need_offset) {
  if (!need_size && !need_csize && !need_offset) return;
  uint64_t pos = extra;
  const uint64_t end = extra + extra_len;
  while (pos + 4 <= end) {
    const uint16_t id = r.u16(pos), len = r.u16(pos + 2);
    if (pos + 4 + len > end) break;
    if (id == 1) {
      uint64_t q = pos + 4;
      auto take = [&](uint64_t& out, bool wanted) {
        if (!wanted) return;
        if (q + 8 > pos + 4 + len) r.fail("entry '" + e.name + "': zip64 extra field too short");
        out = r.u64(q);
        q += 8;
      };
      take(e.size, need_size);
      take(e.compressed_size, need_csize);
      take(local, need_offset);
      return;
    }
    pos += 4 + len;
  }
  r.fail("entry '" + e.name + "': sizes of 0xffffffff without a zip64 extra field");
}

}  // namespace

uint32_t crc32(std::string_view bytes) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xffffffffu;
  for (unsigned char b : bytes) c = table[(c ^ b) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

bool looks_like_zip(std::string_view bytes) { return bytes.size() >= 4 && bytes.substr(0, 4) == "PK\x03\x04"; }

std::vector<ZipEntry> read_zip_index(std::string_view bytes, const std::string& origin) {
  const Reader r(bytes, origin);
  const uint64_t end = find_end_record(r);
  uint64_t count = r.u16(end + 10), cd_size = r.u32(end + 12), cd_offset = r.u32(end + 16);
  if (r.u16(end + 4) != 0 || r.u16(end + 6) != 0 || r.u16(end + 8) != count)
    r.fail("multi-disk archives are not supported");
  uint64_t cd_limit = end;  // the central directory ends where the (zip64) end records start
  // PyTorch's writer always adds the zip64 records; other writers only when a field overflows.
  const bool zip64 = end >= kZip64LocatorSize && r.u32(end - kZip64LocatorSize) == kZip64LocatorSig;
  if (!zip64 && (count == 0xffff || cd_size == 0xffffffffu || cd_offset == 0xffffffffu))
    r.fail("zip64 sizes without a zip64 end of central directory locator");
  if (zip64) {
    const uint64_t z = r.u64(end - kZip64LocatorSize + 8);
    r.need(z, kZip64EndSize, "zip64 end of central directory");
    if (r.u32(z) != kZip64EndSig) r.fail("bad zip64 end of central directory signature");
    if (z + kZip64EndSize > end - kZip64LocatorSize) r.fail("zip64 end of central directory overlaps the locator");
    count = r.u64(z + 32);
    cd_size = r.u64(z + 40);
    cd_offset = r.u64(z + 48);
    cd_limit = z;
  }
  if (cd_offset > cd_limit || cd_size != cd_limit - cd_offset)
    r.fail("central directory (offset " + std::to_string(cd_offset) + ", " + std::to_string(cd_size) +
           " bytes) does not end where the end record starts (byte " + std::to_string(cd_limit) + ")");
  if (count > cd_size / kCentralSize) r.fail(std::to_string(count) + " entries do not fit in the central directory");

  std::vector<ZipEntry> entries;
  entries.reserve(count);
  std::set<std::string_view> names;
  uint64_t pos = cd_offset;
  for (uint64_t i = 0; i < count; ++i) {
    r.need(pos, kCentralSize, "central directory header");
    if (pos + kCentralSize > cd_limit || r.u32(pos) != kCentralSig)
      r.fail("bad central directory header " + std::to_string(i) + " at byte " + std::to_string(pos));
    ZipEntry e;
    const uint16_t flags = r.u16(pos + 8);
    e.method = r.u16(pos + 10);
    e.crc32 = r.u32(pos + 16);
    e.compressed_size = r.u32(pos + 20);
    e.size = r.u32(pos + 24);
    const uint64_t name_len = r.u16(pos + 28), extra_len = r.u16(pos + 30), comment_len = r.u16(pos + 32);
    uint64_t local = r.u32(pos + 42);
    const uint64_t next = pos + kCentralSize + name_len + extra_len + comment_len;
    if (next > cd_limit) r.fail("central directory header " + std::to_string(i) + " reaches beyond the directory");
    const std::string_view name = r.view(pos + kCentralSize, name_len);
    e.name = std::string(name);
    if (e.name.empty()) r.fail("entry " + std::to_string(i) + " has an empty name");
    if (!names.insert(name).second) r.fail("entry '" + e.name + "' appears twice");
    if (flags & 1) r.fail("entry '" + e.name + "' is encrypted");
    if (e.method != 0 && e.method != 8)
      r.fail("entry '" + e.name + "': compression method " + std::to_string(e.method) + " (expected 0 stored or 8 deflate)");
    apply_zip64_extra(r, pos + kCentralSize + name_len, extra_len, e, local, e.size == 0xffffffffu,
                      e.compressed_size == 0xffffffffu, local == 0xffffffffu);
    // The local header: same name, then the data, all before the central directory.
    r.need(local, kLocalSize, "local header");
    if (local + kLocalSize > cd_offset || r.u32(local) != kLocalSig)
      r.fail("entry '" + e.name + "': bad local header at byte " + std::to_string(local));
    const uint64_t local_name_len = r.u16(local + 26), local_extra_len = r.u16(local + 28);
    if (local + kLocalSize + local_name_len > cd_offset || r.view(local + kLocalSize, local_name_len) != name)
      r.fail("entry '" + e.name + "': the local header names another file");
    e.data_offset = local + kLocalSize + local_name_len + local_extra_len;
    if (e.data_offset > cd_offset || e.compressed_size > cd_offset - e.data_offset)
      r.fail("entry '" + e.name + "' (" + std::to_string(e.compressed_size) + " bytes at byte " +
             std::to_string(e.data_offset) + ") reaches into the central directory (truncated?)");
    if (e.method == 0) {
      if (e.compressed_size != e.size)
        r.fail("stored entry '" + e.name + "' has sizes " + std::to_string(e.compressed_size) + " and " +
               std::to_string(e.size));
      const uint32_t actual = crc32(r.view(e.data_offset, e.size));
      if (actual != e.crc32)
        r.fail("CRC-32 mismatch in entry '" + e.name + "' (the file is corrupt: a changed byte)");
      e.crc_checked = true;
    }
    entries.push_back(std::move(e));
    pos = next;
  }
  if (pos != cd_offset + cd_size) r.fail("central directory holds more than its " + std::to_string(count) + " entries");
  return entries;
}

std::string_view zip_entry_data(std::string_view bytes, const ZipEntry& entry) {
  return bytes.substr(entry.data_offset, entry.compressed_size);
}

}  // namespace toi
