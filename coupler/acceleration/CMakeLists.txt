# acceleration library (being written)
