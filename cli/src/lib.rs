//! the granhop launcher and command-line tools
