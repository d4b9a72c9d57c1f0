//! IEC Kaimal turbulence generator (placeholder, filled below).
