CLASSES = ("healthy", "crack", "rub", "crack_rub")
class DetectorConfig: pass
def classify_window(*a, **k): raise NotImplementedError
