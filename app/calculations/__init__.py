"""The reductions offered over HTTP: request and response shapes, and their conversion to
and from the pure reduction types. The persistent sessions use the same reading shapes."""
