"""sa-qd: sa_qd_master."""
