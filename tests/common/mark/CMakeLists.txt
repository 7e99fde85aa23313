vsgrasp_test(payload_test payload_test.cc vsgrasp_mark)
# Decoded back by an independent decoder (WeChatQRCode) and by libapriltag.
vsgrasp_test(mark_test mark_test.cc vsgrasp_mark opencv_wechat_qrcode)
