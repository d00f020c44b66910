# SPDX-License-Identifier: MIT OR Apache-2.0
"""Progress of long operators through the window manager's progress API
(``progress_begin`` / ``progress_update`` / ``progress_end``: the cursor's counter in the UI).

``LOG`` keeps the last runs (label, total, last value) so that tests can see the reports.
"""

LOG = []


class Progress:
    """``with Progress(context, "Settle", frames) as p: p.update(k)``; always ends."""

    def __init__(self, context, label, total):
        self.wm = getattr(context, "window_manager", None)
        self.label = label
        self.total = max(1, int(total))
        self.value = 0

    def __enter__(self):
        if self.wm is not None:
            self.wm.progress_begin(0, self.total)
        return self

    def update(self, value):
        self.value = min(int(value), self.total)
        if self.wm is not None:
            self.wm.progress_update(self.value)

    def __exit__(self, *exc):
        if self.wm is not None:
            self.wm.progress_end()
        LOG.append((self.label, self.total, self.value))
        del LOG[:-32]
        return False
