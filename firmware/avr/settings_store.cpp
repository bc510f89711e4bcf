#include "settings_store.h"

#include <avr/eeprom.h>

namespace {

struct Record {
  uint16_t version;
  mecanum_fw::Settings settings;
  uint16_t crc;
};

uint16_t record_crc(const Record& r) {
  return mecanum_fw::crc16(reinterpret_cast<const uint8_t*>(&r), sizeof r - sizeof r.crc);
}

}  // namespace

namespace settings_store {

bool load(mecanum_fw::Settings& s) {
  Record r;
  eeprom_read_block(&r, reinterpret_cast<const void*>(0), sizeof r);
  if (r.version == mecanum_fw::kSettingsVersion && r.crc == record_crc(r)) {
    s = r.settings;
    return true;
  }
  mecanum_fw::settings_defaults(s);
  save(s);
  return false;
}

void save(const mecanum_fw::Settings& s) {
  Record r;
  r.version = mecanum_fw::kSettingsVersion;
  r.settings = s;
  r.crc = record_crc(r);
  eeprom_update_block(&r, reinterpret_cast<void*>(0), sizeof r);  // writes changed bytes only
}

}  // namespace settings_store
