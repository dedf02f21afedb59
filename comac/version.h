#pragma once

namespace comac {
const char* version();  // "0.1.0"
}
