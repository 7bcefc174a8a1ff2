"""Skip markers for tests that need NASA's T2_polynomial_aerodatabase.mat. The tests are an edge like the CLI: they
read FTGC_GTM_DATA (tests/conftest.py defaults it to ../shared/data/gtm) and pass the path on explicitly."""

from __future__ import annotations

import os

import pytest

from ftgc_codegen.models.gtm.data import HOW_TO_GET, find_path

GTM_PATH = find_path(os.environ.get("FTGC_GTM_DATA"))
skip_no_gtm = pytest.mark.skipif(GTM_PATH is None, reason=f"NASA GTM database not found: {HOW_TO_GET}")
needs_gtm = [pytest.mark.gtm, skip_no_gtm]  # use as a module's pytestmark
