"""Pure measures of the human: gaze engagement (DGEI 2.0), AOIs, HMMs, comfort, naturalness."""
