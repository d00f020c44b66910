#!/bin/sh
# The `desc` area needs nothing installed: the convex hull is our own exact Quickhull (no Qhull,
# libclang or bindgen) and plot labels use the embedded DejaVu Sans. Kept so that the list of
# per-area install scripts stays one per area. Idempotent.
exit 0
