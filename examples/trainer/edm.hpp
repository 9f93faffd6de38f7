// EDM
