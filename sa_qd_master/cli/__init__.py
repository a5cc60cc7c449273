"""The ``sa-qd`` command: one sub-command per module, shared flags in one place."""
