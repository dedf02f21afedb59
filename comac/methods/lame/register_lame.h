// comac_lame's entry point: makes "lame" available to make_method. The library holds LAME's
// CHOLMOD solver path; an embedder who wants LAME links comac::lame and calls this once
// before making methods (calling it again is harmless).
#pragma once

namespace comac::methods {
void register_lame();
}  // namespace comac::methods
