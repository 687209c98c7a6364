name: full20
