# qlasim::qla (the QLA compiler backend and learner) arrives with issue 4.
