"""The learned labelling model: the CRF estimator (:mod:`.estimator`) and its Viterbi
decoder (:mod:`.decode`)."""
