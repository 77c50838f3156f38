"""Fast, isolated tests of one algorithm or module each."""
