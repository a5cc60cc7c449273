"""sa-qd: sa_qd_worker."""
