"""001's attention engine: skeleton features, curiosity score, habituation, the guestbase."""
