"""sa-qd: sa_qd_assist."""
