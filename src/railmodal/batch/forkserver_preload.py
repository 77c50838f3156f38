"""Preloaded by the batch's :mod:`multiprocessing` fork server, and only there.

Importing this module makes the importing process die with its parent
(:func:`railmodal.batch.lifeline.die_with_parent`), the one import-time effect in railmodal:
the fork server is a child of the batch driver, and the only code railmodal can run in it is
the list of modules it preloads. It also imports the OMA once, so that workers forked from
the server start without importing it again.
"""

from __future__ import annotations

import importlib

from railmodal.batch.lifeline import die_with_parent

die_with_parent()
for _module in ("railmodal.batch.runner", "railmodal.oma.analysis"):
    importlib.import_module(_module)  # preloaded for the workers
