#pragma once
// Settings in EEPROM: [version u16][settings][crc16 over version + settings].
// Invalid version or CRC -> factory defaults (and they are written back).
#include "settings.h"

namespace settings_store {

/// Loads the settings; returns false when the defaults had to be used.
bool load(mecanum_fw::Settings& s);
void save(const mecanum_fw::Settings& s);

}  // namespace settings_store
