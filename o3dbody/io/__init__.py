"""Input and output: the readers (:mod:`.read`), the output bundle written
and read back (:mod:`.bundle`), the body.json schema (:mod:`.schema`)."""
