"""The accuracy-versus-time sweep behind tools/bench (stdlib, numpy, matplotlib, OpenImageIO)."""
