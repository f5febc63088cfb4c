"""The shared offline logs every method of a comparison trains on (README.md, "Offline logs").

cache.py           made once per (task, budget dataset settings, seed) by the task's scripted expert, cached
                   and checksummed; or the user's own file (`--dataset`)
robomimic_hdf5.py  the file: robomimic's HDF5 layout, with a sha256 checksum beside it

In memory they are a harness.dataset.OfflineDataset, what a method sees (TrainContext.dataset).
"""
