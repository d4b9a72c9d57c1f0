//! Result files (OpenFAST .out, CSV, MCAP), readers of reference outputs, comparison metrics.
