"""Controllers: virtual heading model, undersampled MPC, NMFC, position/attitude cascade, PSO (Sec. IV-V)."""
from pathlib import Path

#: the tuned heading-MPC settings ``longtake tune`` writes and ``run`` reads (package data; here,
#: apart from :mod:`.tuning`, so that the CLI's parser names it without importing the MPC)
DEFAULT_TUNED_PATH = Path(__file__).with_name("tuned_heading.json")
