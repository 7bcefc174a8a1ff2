"""Skip markers for tests that need NASA's T2_polynomial_aerodatabase.mat (located via FTGC_GTM_DATA)."""

from __future__ import annotations

import pytest

from ftgc_codegen.models.gtm.data import HOW_TO_GET, find_path

GTM_PATH = find_path()
skip_no_gtm = pytest.mark.skipif(GTM_PATH is None, reason=f"NASA GTM database not found: {HOW_TO_GET}")
needs_gtm = [pytest.mark.gtm, skip_no_gtm]  # use as a module's pytestmark
