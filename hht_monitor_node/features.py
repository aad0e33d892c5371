class FeatureConfig: pass
def window_features(*a, **k): raise NotImplementedError
