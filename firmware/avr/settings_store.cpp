#include "settings_store.h"

#include <avr/eeprom.h>
#include <avr/io.h>

namespace {

struct Record {
  uint16_t version;
  mecanum_fw::Settings settings;
  uint16_t crc;
};
constexpr uint8_t kSize = sizeof(Record);

const mecanum_fw::Settings* source;
uint8_t next = kSize;  // next byte to write; kSize = idle
uint16_t crc;

uint8_t record_byte(uint8_t i) {
  if (i < 2) return static_cast<uint8_t>(mecanum_fw::kSettingsVersion >> (8 * i));
  i = static_cast<uint8_t>(i - 2);
  if (i < sizeof(mecanum_fw::Settings)) return reinterpret_cast<const uint8_t*>(source)[i];
  return static_cast<uint8_t>(crc >> (8 * (i - sizeof(mecanum_fw::Settings))));
}

}  // namespace

namespace settings_store {

bool load(mecanum_fw::Settings& s) {
  Record r;
  eeprom_read_block(&r, reinterpret_cast<const void*>(0), sizeof r);
  if (r.version == mecanum_fw::kSettingsVersion &&
      r.crc == mecanum_fw::crc16(reinterpret_cast<const uint8_t*>(&r), sizeof r - sizeof r.crc)) {
    s = r.settings;
    return true;
  }
  mecanum_fw::settings_defaults(s);
  return false;
}

void save(const mecanum_fw::Settings& s) {
  const uint8_t version[2] = {static_cast<uint8_t>(mecanum_fw::kSettingsVersion),
                              static_cast<uint8_t>(mecanum_fw::kSettingsVersion >> 8)};
  crc = mecanum_fw::crc16(reinterpret_cast<const uint8_t*>(&s), sizeof s,
                          mecanum_fw::crc16(version, 2));
  source = &s;
  next = 0;
}

void poll() {
  if (next >= kSize || (EECR & _BV(EEPE))) return;  // idle, or a byte still being written
  uint8_t* const addr = reinterpret_cast<uint8_t*>(next);
  const uint8_t b = record_byte(next);
  // EEPE is clear, so neither call waits.
  if (eeprom_read_byte(addr) != b) eeprom_write_byte(addr, b);
  ++next;
}

}  // namespace settings_store
